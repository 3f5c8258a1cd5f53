"""The wheel/rail layer's step as data and stages (docs/architecture.md).

* :mod:`.frame`: the step frame (what one step computes, named arrays with shapes and units)
  and the packed geometry path's fixed buffers (allocated once per model);
* the stages moved out of :class:`wheelrail_mj.solver.WheelRailSolver` so far, each with its
  numpy and compiled versions of one signature: :mod:`.creep` (creep terms, with
  :mod:`.creep_fused`), :mod:`.response` (MuJoCo's response), :mod:`.selection` (candidate rows
  of the unilateral solve), :mod:`.forces` (forces into MuJoCo), :mod:`.flange` (the flange
  force of §1.4.3), :mod:`.tread` (the tread choice), :mod:`.pairing` (two-point pairing),
  :mod:`.rows` (point rows, the second contacts' rows), :mod:`.records` (the step's record),
  :mod:`.jump` (contact-jump correction), :mod:`.events` (lift, landing, derailment),
  :mod:`.contact_mode` (the contact normal mode's injection into MuJoCo), :mod:`.solve` (the
  unilateral solve's linear system, readable version), :mod:`.active_set` (the unilateral
  solve: the active set and the system's numpy, sparse and dense versions),
  :mod:`.contact_search` (the track frames and the contact search), :mod:`.integrate`
  (MuJoCo's part after the layer: ``mj_step2`` or the Euler shortcut).
"""
