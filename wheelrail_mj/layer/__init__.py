"""The wheel/rail layer's step as data and stages (docs/architecture.md).

:mod:`.frame` holds the step frame (what one step computes, named arrays with shapes and units)
and the packed geometry path's fixed buffers (allocated once per model).
"""
