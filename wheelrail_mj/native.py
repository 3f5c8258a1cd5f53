"""Native MuJoCo wheel/rail contact: collision geoms generated from the profiles.

The *native* contact mode switches the package's wheel/rail layer off and lets MuJoCo's own
collision detection and soft-constraint friction carry the wheels on the rails. This module
generates that collision geometry with :class:`mujoco.MjSpec` for any annotated vehicle
(``wheelrail:wheel:*`` and ``wheelrail:track`` in its MJCF, see docs/mjcf_annotations.md), from the
same wheel and rail profiles the custom layer uses, without editing the MJCF.

Representation (and why)
------------------------
MuJoCo collides only convex primitives and convex meshes. A polygonal mesh of a body of
revolution on the *spinning* wheel presents a different facet to the rail at every instant: the
contact normal and depth jump at facet rate and the wheel chatters and loses speed (measured: the
convex-mesh rows of docs/native_contact.md, from ``benchmarks/bench_native.py``). A primitive
that is a body of revolution about the axle is unchanged by the spin, so MuJoCo sees a smooth,
stationary contact. Per wheel:

* **tread**: an ellipsoid of revolution about the axle (semi-axes ``a, c, a``, ``c`` along the
  axle), centred on the axle at profile coordinate ``s_c``. Its meridian, in the wheel profile
  coordinates (``s`` toward the field side, radius ``ρ``), is
  ``ρ(s) = a sqrt(1 - ((s - s_c)/c)²)``. Written with the ellipse parameter ``θ`` of the contact
  point (``s - s_c = c sin θ``, ``ρ = a cos θ``) its slope and meridian radius of curvature are
  ``tan γ_w = (a/c) tan θ`` and ``R_w = (a² sin²θ + c² cos²θ)^{3/2} / (a c)``. Eliminating
  ``a = r_c / cos θ`` and ``c = a tan θ / tan γ_w`` gives the closed form used here:

      ``sin²θ = R_w tan²γ_w / (r_c (1 + tan²γ_w)^{3/2})``                              (N.1)

  so an ellipsoid is fixed by the rolling radius at the contact ``r_c``, the slope ``tan γ_w``
  and the transverse radius ``R_w`` (large: the tread of a real wheel is nearly straight).
* **rail crown**: a capsule along the track, its radius ``R_r`` the osculating radius of the
  placed rail surface ``μ(u2)`` at the nominal contact point (UIC60: the R300 crown), its axis
  placed so the capsule passes through the nominal rail contact point ``P0`` with the normal of
  slope ``tan γ_w``: in the centred pose the native contact sits at the true contact point, with
  the true ride height and contact-point spacing ``2e``.
* **conicity**: for two convex profiles (meridian radius ``R_w`` on the wheel, ``R_r`` on the rail)
  in contact at normal angle ``γ_w``, a lateral shift ``y`` of the wheel toward its field side
  (the wheel free to rise to stay in contact) turns the normal by ``dγ = y / (cos γ_w (R_w + R_r))``
  and moves the contact along the wheel meridian by ``R_w dγ``, so the rolling radius changes by
  ``dr = R_w sin γ_w dγ``:

      ``λ_native = dr/dy = tan γ_w R_w / (R_w + R_r)``                                   (N.2)

  (a pure cone, ``R_w → ∞``, gives ``λ = tan γ``, the textbook result). The tread slope is chosen
  so that (N.2) equals the conicity ``λ`` of the true profile pair, measured by the same
  rolling-radius slope ``dr/dy`` on the true profiles (:func:`profile_pair_conicity`):
  ``tan γ_w = λ (R_w + R_r) / R_w``. The Klingel wavelength ``2π sqrt(r0 e / λ)`` of the native
  wheelset then matches the true one; the price is a contact angle ``γ_w`` larger than ``atan λ``
  by the factor ``1 + R_r/R_w`` (1.5 % with the defaults on UIC60) and, where the true contact
  angle differs from the conicity (S1002 on UIC60: contact jumps, concave throat), a contact angle
  that is not the true one: the gravitational stiffness differs.
* **flange**: a second ellipsoid of revolution per flanged wheel, its crest radius the flange-tip
  radius ``r0 + F(s_tip)``, its meridian through the flank point of steepest slope (S1002: 70°)
  with that slope; it collides only with a **gauge-corner capsule** along the rail whose radius
  is the osculating radius of ``μ(u2)`` at the rail point of the same slope (UIC60: R13). The R300
  crown capsule is far too wide to carry a flange (at 36 mm from its top a 300 mm circle is only
  2 mm lower, where the real head has turned down its gauge face), hence two rail capsules, each
  colliding only with its own wheel geom: a two-point contact as in §1.4.3.

Only wheel geom ↔ rail geom of the same side collide (contype/conaffinity bits above the ones a
model normally uses; the vehicle's own geoms keep their bits, so they never collide with these).
The geoms of the spinning wheel bodies that existed in the vehicle (visual placeholders) have
their collisions switched off.

Contact model: ``condim=3`` (two-axis Coulomb friction, elliptic cone) by default. ``condim=4``
would add a torsional (spin) friction with a contact-patch length scale that has no counterpart
in Kalker's linear spin creep, and ``condim=6`` rolling friction that dissipates the rolling
motion (real rolling resistance is ~1e-3 of the load); both are available but off by default.
Elliptic cones because the tangential force of a rolling contact has arbitrary direction in the
tangent plane; pyramidal cones couple the two friction axes to the normal force unequally.
The contact is soft (MuJoCo's impedance model): ``solref = (SOLREF_STEPS · timestep, 1)``, the
stiffest time constant MuJoCo resolves at that step, gives micrometre static penetration.

Track: a straight track is carried by one capsule per rail geom over its length. On a curve the
rail is a chain of capsules whose ends lie on the rail line; a chord of length ``ℓ`` on a rail of
radius ``R`` deviates from the arc by at most the sagitta ``ℓ²/(8R)``; segments are sized so this
chord error stays below :data:`CHORD_TOLERANCE` (50 µm): ``ℓ = sqrt(8 R ε)`` (0.14 m at R = 50 m).
Neighbouring capsules overlap at their common end sphere, so over a joint (within ~±1 mm of it)
the wheel has two contacts, each pushing with the full soft-contact force: the wheel hops by
about its static penetration (0.04 µm at dt = 2e-4 s) and loses contact for a step now and then
(measured: 1 contact-free step over 36 joints at 10 m/s; leaving gaps of 0.5 to 2 mm between
the capsules changes nothing). A straight track has one capsule per rail geom and no joints.

Measured (``benchmarks/bench_native.py``: free wheelset, r0 = 0.425 m, 1022 kg, UIC60 1:40,
straight, 70 m runs, initial yaw 2 mrad, 10/20/30 m/s)
-------------------------------------------------------------------------------------------
* Ellipsoid tread on capsule rail rolls smoothly: total vertical contact force / weight = 1.0000
  with std 3e-6 (10 m/s) to 3e-5 (30 m/s) on the cone, 1e-5 to 1e-4 on S1002; no speed loss
  (< 1e-5 over 70 m): rolling without slip is lossless under Coulomb stick.
* It does **not** self-centre or hunt: the lateral motion is the kinematic (Klingel) sinusoid at
  every speed, its amplitude constant to ±2 % at dt = 2e-4 s and slowly *growing* at dt = 1e-3 s
  (+3 % at 10 m/s, +10 % at 30 m/s on the cone over 70 m; S1002 at 30 m/s grows from 3 to 6 mm
  into flange contact): energy creeps in through the soft contact at the coarse step. Use
  dt <= 2e-4 s for native runs above 20 m/s.
* Wavelength, independent of speed and step (Coulomb stick = pure rolling kinematics):
  1:20 cone 15.66 m against Klingel's 15.82 m (−1.0 %); S1002 (designed to tan γe = 0.174 at
  3 mm) 8.23 m against 8.52 m (−3.4 %). Both deviations are the wheelset-roll term of a rail
  of finite crown radius, which Klingel's knife-edge formula leaves out: the roll φ ≈ λ y / e
  turns the contact normals and moves the rail contact point by ``R_r φ``, so the effective
  conicity is ``λ (1 + λ R_r / e)`` and ``L = L_Klingel (1 + λ R_r / e)^(-1/2)``: −0.99 % for the
  cone, −3.3 % for S1002 (R_r = 0.3 m, e = 0.75 m). A 2 m instead of 20 m tread meridian radius
  changes the cone's wavelength by only 0.13 %: the design (N.2) holds the conicity.
* Polygonal convex-mesh cones chatter and derail: a 32-facet frustum (2 mm facet depth) and even
  a 128-facet one (0.13 mm) bounce at facet frequency (std of the normal force 2 to 15 × the
  weight), lose 1 to 5 % of their speed and leave the rails within the 70 m run at all speeds.
* Cost: ~20 µs per step for the wheelset (MuJoCo's GJK on two ellipsoid/capsule pairs).

Limits of the native mode (what the comparison shows)
-----------------------------------------------------
* Friction is regularised Coulomb (a viscous law in the stick regime whose coefficient follows
  from solref/impratio, not from Kalker): creep forces, hence hunting and curving, are wrong.
* One ellipsoid reproduces the rolling radius, contact position and conicity at one point of the
  profile only; the contact-point jumps of worn or S1002/UIC60 pairs are not represented.
* Contact patch, Hertz stiffness, spin creep are absent; the normal force is a soft-constraint
  force with micrometre penetration.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

# -- design constants -------------------------------------------------------------------------
# Transverse (meridian) radius R_w of the tread ellipsoid at the contact [m]. Large, so the
# native contact angle exceeds the conicity by only R_r / R_w (N.2); bounded by (N.1), which
# needs R_w < r_c (1 + tan²γ)^{3/2} / tan²γ (180 m at tan γ = 0.05). 20 m keeps the ellipsoid's
# axial semi-axis ~3 m, an aspect ratio GJK handles with the default iteration count.
DEFAULT_TREAD_LATERAL_RADIUS = 20.0
# Upper bound of sin²θ (N.1) of the tread contact point: θ = 45° at most keeps the ellipsoid's
# axial semi-axis c = a tan θ / tan γ finite and the contact off its steep ends.
MAX_TREAD_SIN2 = 0.5
# The rail crown capsule radius is the osculating radius of μ(u2) at the contact, clamped here [m].
MIN_RAIL_RADIUS = 0.005
MAX_RAIL_RADIUS = 1.0
# Amplitude [m] of the EN 15302 equivalent conicity the tread is designed to: 3 mm, the amplitude
# at which EN 15302 / UIC 518 report tan γe; the Δr table spans it plus a margin, 0.1 mm steps.
CONICITY_AMPLITUDE = 3.0e-3
CONICITY_MARGIN = 1.0e-3
CONICITY_STEP = 1.0e-4
CONICITY_ZERO = 1.0e-6  # |tan γe| below this is a cylinder (round-off of the Δr table)
CONTACT_SCAN_STEP = 2.0e-5  # [m] grid of the min-gap scan before the parabolic refinement
# A profile steeper than this somewhere on its flange side has a flange that needs its own geom.
FLANGE_MIN_SLOPE = math.tan(math.radians(45.0))
FLANGE_SLOPE_BAND = 0.01  # [rad] the flank point is the middle of the band this close to max slope
CHORD_TOLERANCE = 5.0e-5  # [m] max deviation of a curved rail's capsule chain from the arc
MAX_SEGMENT_LENGTH = 10.0
# Half-length [m] of a wheel-following rail capsule: covers the wheel's contact point for any
# attack angle and for the flange lead (< 0.1 m); the tangent capsule departs from a R = 20 m
# rail by x²/(2R) = 6 mm at its ends, far from the contact.
FOLLOW_HALF_LENGTH = 0.4  # [m] on curves, whatever the tolerance allows
DEFAULT_STRAIGHT_LENGTH = 500.0  # [m] rail length when the track (and the caller) give none
TRACK_LEAD = 20.0  # [m] rail laid behind s = 0 (the vehicle may start there or roll back)
# Newton's stopping tolerance is relative to the cost, which a kinematic driver's armature
# (1e12 kg, models/wheelset, callbacks/constant_speed.py) inflates: at MuJoCo's 1e-8 the solver
# stops after 0 iterations and the contact forces of a preloaded wheelset oscillate by 7 % at
# 490 Hz (measured); 1e-12 converges (1-2 Newton iterations) to the static load exactly.
SOLVER_TOLERANCE = 1e-12
SOLREF_STEPS = 2.0  # solref time constant in timesteps: the smallest MuJoCo resolves (refsafe)
SOLREF_DAMPRATIO = 1.0
DEFAULT_SOLIMP = (0.95, 0.99, 1.0e-4, 0.5, 2.0)  # stiff impedance over a 0.1 mm width
DEFAULT_TORSIONAL_FRICTION = 0.0  # [m] used only with condim >= 4
DEFAULT_ROLLING_FRICTION = 0.0  # [m] used only with condim = 6
# contype/conaffinity bits reserved for the native geoms (models use bit 0 by default): one bit
# per distinct rail capsule line (crown or gauge corner of one side for one wheel design), so a
# wheel collides only with the capsules designed for it.
FIRST_NATIVE_BIT = 16
LAST_NATIVE_BIT = 30
NATIVE_BIT_MASK = sum(1 << b for b in range(FIRST_NATIVE_BIT, LAST_NATIVE_BIT + 1))
RAIL_KEY_DIGITS = 9  # designs whose capsule axes agree to 1e-9 m share the rail geoms
WHEEL_RGBA = (0.85, 0.55, 0.2, 0.35)
RAIL_RGBA = (0.4, 0.4, 0.45, 0.6)
NATIVE_GEOM_GROUP = 3  # hidden by default in the viewer: the ellipsoids are long
SIDE_SIGN = {"left": 1.0, "right": -1.0}
HOME_KEY = "home"  # the keyframe the loader starts from (docs/mjcf_annotations.md)


class NativeModelError(ValueError):
    """The vehicle cannot be given native collision geometry; the message says why and the fix."""


@dataclass(frozen=True)
class WheelNativeDesign:
    """The native geometry of one wheel, in the wheel's profile coordinates (``s`` to the field
    side, radius about the axle) and the rail's side-local track coordinates (``y`` to the field
    side, from the track centre, ``z`` up).

    Attributes
    ----------
    name, side : str
    s_contact : float [m]            nominal (centred-pose) contact point on the wheel profile
    rolling_radius : float [m]       ``r0 + F(s_contact)``
    true_slope : float               ``tan γ0`` of the true profiles at the nominal contact
    conicity : float                 ``λ`` of the true pair (:func:`profile_pair_conicity`)
    tread_slope : float              ``tan γ_w`` of the tread ellipsoid at the contact (N.2)
    tread_lateral_radius : float [m] ``R_w``, meridian radius of the tread ellipsoid at contact
    tread_a, tread_c, tread_centre_s : float [m]   ellipsoid semi-axes and centre (N.1)
    rail_radius : float [m]          crown capsule radius ``R_r``
    rail_centre : (2,) [m]           crown capsule axis, side-local ``(y, z)``
    rail_contact : (2,) [m]          nominal rail contact point ``P0``, side-local ``(y, z)``
    has_flange : bool
    flange_s, flange_slope : float   flank point on the wheel profile and ``-F'`` there
    flange_a, flange_c, flange_centre_s : float [m]   flange ellipsoid
    gauge_radius : float [m]         gauge-corner capsule radius
    gauge_centre : (2,) [m]          gauge-corner capsule axis, side-local ``(y, z)``
    """

    name: str
    side: str
    s_contact: float
    rolling_radius: float
    true_slope: float
    conicity: float
    tread_slope: float
    tread_lateral_radius: float
    tread_a: float
    tread_c: float
    tread_centre_s: float
    rail_radius: float
    rail_centre: tuple[float, float]
    rail_contact: tuple[float, float]
    has_flange: bool
    flange_s: float = math.nan
    flange_slope: float = math.nan
    flange_a: float = math.nan
    flange_c: float = math.nan
    flange_centre_s: float = math.nan
    gauge_radius: float = math.nan
    gauge_centre: tuple[float, float] = (math.nan, math.nan)

    @property
    def native_conicity(self) -> float:
        """``λ`` of the native geometry by (N.2)."""
        return native_conicity(self.tread_slope, self.tread_lateral_radius, self.rail_radius)


@dataclass(frozen=True)
class NativeModel:
    """A vehicle compiled with native wheel/rail collision geometry.

    Attributes
    ----------
    model : mujoco.MjModel
    spec : mujoco.MjSpec           the edited spec (``spec.to_xml()`` writes the native MJCF)
    wheel_names : tuple of str     in the vehicle's wheel order
    wheel_geom_ids : (n_wheels,) int    tread ellipsoid geom of each wheel
    flange_geom_ids : (n_wheels,) int   flange ellipsoid geom, -1 where the profile has no flange
    rail_geom_ids : (n_rail,) int        every rail capsule (crown and gauge corner, both sides)
    crown_geom_ids, gauge_geom_ids : dict side -> (k,) int   all crown / gauge capsules of a side
    tread_rail_geom_ids, flange_rail_geom_ids : tuple of (k,) int, per wheel: the capsules its
                                   tread (flange) collides with (empty: no flange)
    designs : tuple of WheelNativeDesign
    condim : int
    cone : str
    chord_error : float [m]        max sagitta of the curved rail chains (0 on straight track)
    disabled_geom_ids : (k,) int   the vehicle's own geoms whose collisions were switched off
    follower : RailFollower | None  ``rails="follow"``: moves the per-wheel rail capsules
    """

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    wheel_names: tuple[str, ...]
    wheel_geom_ids: np.ndarray
    flange_geom_ids: np.ndarray
    rail_geom_ids: np.ndarray
    crown_geom_ids: dict[str, np.ndarray]
    gauge_geom_ids: dict[str, np.ndarray]
    tread_rail_geom_ids: tuple[np.ndarray, ...]
    flange_rail_geom_ids: tuple[np.ndarray, ...]
    designs: tuple[WheelNativeDesign, ...]
    condim: int
    cone: str
    chord_error: float
    disabled_geom_ids: np.ndarray
    follower: RailFollower | None = None


class RailFollower:
    """Moves the per-wheel rail capsules of ``rails="follow"`` to each wheel's local track.

    Each capsule lies on a mocap body whose x axis is the rail direction IC1 at the point C of
    the centreline nearest to its wheel (§1.2.2), at the designed side-local lateral position
    and height in {IC}. Mocap bodies have no velocity, as a rail should; moving them along the
    tangent does not move the capsule's surface near the wheel.

    Attributes
    ----------
    track : Track
    site_ids : (n_wheels,) int   frozen-wheel sites
    wheel : (k,) int             the wheel of each capsule
    mocap : (k,) int             mocap index of each capsule's body
    y, z : (k,) [m]              capsule axis in {IC}: lateral (left +) and height
    """

    def __init__(
        self,
        track: Any,
        site_ids: np.ndarray,
        wheel: np.ndarray,
        mocap: np.ndarray,
        y: np.ndarray,
        z: np.ndarray,
    ) -> None:
        self.track = track
        self.site_ids = site_ids
        self.wheel = wheel
        self.mocap = mocap
        self.y = y
        self.z = z
        self.s_hint: np.ndarray | None = None

    def update(self, data: mujoco.MjData) -> None:
        """Place every capsule at its wheel's current local track (call before ``mj_step``)."""
        g = np.asarray(data.site_xpos)[self.site_ids]
        fr = self.track.local_frame(g, self.s_hint)
        self.s_hint = fr.s
        pos, quat = follow_pose(fr, self.wheel, self.y, self.z)
        data.mocap_pos[self.mocap] = pos
        data.mocap_quat[self.mocap] = quat


def follow_pose(fr: Any, wheel: np.ndarray, y: np.ndarray, z: np.ndarray):
    """Positions (k, 3) and quaternions (k, 4) of rail capsules at lateral ``y`` and height
    ``z`` in the local track frames ``fr`` of their wheels (``q = q_z(heading) q_x(roll)``,
    the rotation whose columns are IC1, IC2, IC3)."""
    R = fr.R[wheel]
    pos = fr.origin[wheel] + y[:, None] * R[:, 1, :] + z[:, None] * R[:, 2, :]
    h = 0.5 * fr.heading[wheel]
    r = 0.5 * fr.roll[wheel]
    ch, sh, cr, sr = np.cos(h), np.sin(h), np.cos(r), np.sin(r)
    quat = np.stack([ch * cr, ch * sr, sh * sr, sh * cr], axis=1)
    return pos, quat


def _add_follow_rails(
    sp, track, designs, geoms_to_name, wheel_bits, pair_params, flange_solref, sites_xpos
):
    """Mocap rail capsules, one per wheel geom, and the explicit pairs that make them collide."""
    names: dict[int, list[str]] = {}
    rows = []
    fr = track.local_frame(np.asarray(sites_xpos))
    for k, des in enumerate(designs):
        sg = SIDE_SIGN[des.side]
        tname, fname = geoms_to_name[k]
        items = [("crown", tname, des.rail_centre, des.rail_radius, wheel_bits[k][0])]
        if fname:
            items.append(("gauge", fname, des.gauge_centre, des.gauge_radius, wheel_bits[k][1]))
        for kind, wgeom, (y_loc, z), radius, bit in items:
            bname = f"native_follow_{des.name}_{kind}"
            pos, quat = follow_pose(fr, np.array([k]), np.array([sg * y_loc]), np.array([z]))
            body = sp.worldbody.add_body(name=bname, mocap=True, pos=pos[0], quat=quat[0])
            gname = f"{bname}_geom"
            body.add_geom(
                name=gname,
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[-FOLLOW_HALF_LENGTH, 0.0, 0.0, FOLLOW_HALF_LENGTH, 0.0, 0.0],
                size=[radius, 0.0, 0.0],
                contype=0,
                conaffinity=0,
                group=NATIVE_GEOM_GROUP,
                rgba=list(RAIL_RGBA),
                density=0.0,  # a rail: no mass in the model's totals
            )
            params = dict(pair_params[k])
            if kind == "gauge":
                params["solref"] = flange_solref[k]
            sp.add_pair(
                name=f"native_pair_{des.name}_{kind}", geomname1=wgeom, geomname2=gname, **params
            )

            names.setdefault(bit, []).append(gname)
            rows.append((bname, k, sg * y_loc, z))
    return names, rows


# -- closed forms -----------------------------------------------------------------------------


def native_conicity(tread_slope: float, tread_lateral_radius: float, rail_radius: float) -> float:
    """Conicity ``dr/dy`` of a convex tread on a convex rail (N.2).

    Parameters
    ----------
    tread_slope : ``tan γ_w`` at the contact
    tread_lateral_radius : ``R_w`` [m], meridian radius of the wheel at the contact (inf: cone)
    rail_radius : ``R_r`` [m]
    """
    if math.isinf(tread_lateral_radius):
        return float(tread_slope)
    return float(tread_slope * tread_lateral_radius / (tread_lateral_radius + rail_radius))


def ellipse_from_contact(
    rolling_radius: float, slope: float, lateral_radius: float
) -> tuple[float, float, float]:
    """Meridian ellipse of revolution through a contact point (N.1).

    Parameters
    ----------
    rolling_radius : ``r_c`` [m], distance of the contact point from the axle
    slope : ``tan γ_w`` > 0, radius decreasing toward the field side
    lateral_radius : ``R_w`` [m], meridian radius of curvature wanted at the point

    Returns
    -------
    a, c, offset : float [m]
        Radial and axial semi-axes, and the axial distance from the ellipse centre to the point
        (``c sin θ``, toward the field side).
    """
    if slope == 0.0:
        # Contact at the equator (a cylindrical tread): R_w = c² / a there.
        return rolling_radius, math.sqrt(lateral_radius * rolling_radius), 0.0
    t2 = slope * slope
    sin2 = lateral_radius * t2 / (rolling_radius * (1.0 + t2) ** 1.5)
    if not (slope > 0 and 0.0 < sin2 < 1.0):
        raise NativeModelError(
            f"no tread ellipsoid with slope {slope:.4g} and meridian radius {lateral_radius:.4g} m "
            f"at rolling radius {rolling_radius:.4g} m (needs 0 < sin²θ = {sin2:.4g} < 1). fix: "
            "pass a smaller tread_lateral_radius, or check the wheel profile's slope at the tape "
            "circle (a cylinder has no conicity and no ellipsoid tread)"
        )
    th = math.asin(math.sqrt(sin2))
    a = rolling_radius / math.cos(th)
    c = a * math.tan(th) / slope
    return a, c, c * math.sin(th)


def ellipse_slope_radius(a: float, c: float, offset: float) -> tuple[float, float, float]:
    """Radius, slope ``-dρ/ds`` and meridian radius of curvature of the ellipse of semi-axes
    ``a`` (radial) and ``c`` (axial) at axial ``offset`` from its centre (inverse of N.1)."""
    th = math.asin(max(min(offset / c, 1.0), -1.0))
    rho = a * math.cos(th)
    slope = (a / c) * math.tan(th)
    radius = (a * a * math.sin(th) ** 2 + c * c * math.cos(th) ** 2) ** 1.5 / (a * c)
    return rho, slope, radius


# -- profile analysis ---------------------------------------------------------------------------


def _rail_local(rail: Any, side: str):
    """μ, μ', μ'' of a placed rail as functions of the side-local ``y`` (toward the field side)."""
    sg = SIDE_SIGN[side]
    surf = rail.surface

    def f(y: np.ndarray):
        m, m1, m2 = surf.eval(sg * np.asarray(y, dtype=float))
        return m, sg * m1, m2

    lo, hi = surf.domain
    dom = (lo, hi) if sg > 0 else (-hi, -lo)
    return f, dom


def _min_gap_contact(profile: Any, r0: float, rail_f, rail_dom, y_g: np.ndarray):
    """Tread contact (least vertical gap) of an upright wheel whose centre is at side-local
    lateral ``y_g`` (k,), by a dense scan and a parabolic refinement. Returns ``s`` (k,)."""
    lo, hi = profile.domain
    lo_r, hi_r = rail_dom
    s = np.arange(lo, hi, CONTACT_SCAN_STEP)
    y = y_g[:, None] + s[None, :]
    inside = (y >= lo_r) & (y <= hi_r)
    gap = -(r0 + profile.eval(s)[0])[None, :] - rail_f(y)[0]
    gap = np.where(inside, gap, np.inf)
    i = np.clip(np.argmin(gap, axis=1), 1, s.size - 2)
    rows = np.arange(y_g.size)
    g0, g1, g2 = gap[rows, i - 1], gap[rows, i], gap[rows, i + 1]
    den = g0 - 2.0 * g1 + g2
    shift = np.where(np.isfinite(den) & (den > 0), 0.5 * (g0 - g2) / np.where(den > 0, den, 1), 0)
    return s[i] + np.clip(shift, -1.0, 1.0) * CONTACT_SCAN_STEP


def profile_pair_conicity(
    profile: Any,
    r0: float,
    rail: Any,
    side: str,
    y_centre: float,
    *,
    amplitude: float = CONICITY_AMPLITUDE,
) -> tuple[float, float, float]:
    """Nominal contact and equivalent conicity of one upright wheel on its rail (true profiles).

    The wheel is shifted by ``d`` toward its field side; the contact is the point of least
    vertical gap (no roll: the wheel stays upright); ``r(d) = r0 + F(s(d))``. The wheel and its
    mirror image on the other rail form a symmetric wheelset with ``Δr(y) = r(y) − r(−y)``, whose
    EN 15302 equivalent conicity at ``amplitude``
    (:func:`wheelrail_mj.conicity.equivalent_conicity`) is the target. For a pure cone on a
    convex rail ``Δr = 2 λ y`` exactly, so it returns ``λ``.

    Parameters
    ----------
    profile : WheelProfile
    r0 : float [m]
    rail : PlacedRail
    side : "left" | "right"
    y_centre : float [m]   lateral position of the wheel centre G in the track frame (left +)
    amplitude : float [m]  lateral amplitude ŷ of the equivalent conicity

    Returns
    -------
    s0 : float [m]         nominal contact point on the wheel profile
    slope : float          ``tan γ0 = -F'(s0)``
    conicity : float       ``tan γe``
    """
    from wheelrail_mj.conicity import equivalent_conicity

    rail_f, dom = _rail_local(rail, side)
    yg = SIDE_SIGN[side] * y_centre
    span = amplitude + CONICITY_MARGIN
    n = int(math.ceil(span / CONICITY_STEP))
    d = np.linspace(-n * CONICITY_STEP, n * CONICITY_STEP, 2 * n + 1)
    s = _min_gap_contact(profile, r0, rail_f, dom, yg + d)
    r = profile.eval(s)[0]
    dr = r - r[::-1]
    lam = float(equivalent_conicity(d, dr, np.array([amplitude]))[0])
    s0 = float(s[n])
    return s0, float(-profile.eval(s0)[1]), lam


def _osculating(rail_f, y: float) -> tuple[float, np.ndarray]:
    """Osculating radius (convex > 0) and outward unit normal of the rail at side-local ``y``."""
    _, m1, m2 = rail_f(np.array([y]))
    m1, m2 = float(m1[0]), float(m2[0])
    radius = (1.0 + m1 * m1) ** 1.5 / -m2 if m2 < 0 else math.inf
    n = np.array([-m1, 1.0]) / math.sqrt(1.0 + m1 * m1)
    return radius, n


def design_wheel(
    name: str,
    side: str,
    profile: Any,
    r0: float,
    rail: Any,
    y_centre: float,
    *,
    tread_lateral_radius: float = DEFAULT_TREAD_LATERAL_RADIUS,
    conicity: float | None = None,
    flange_s: float | None = None,
) -> WheelNativeDesign:
    """Native geometry of one wheel from its profile and its placed rail (see the module notes).

    Parameters
    ----------
    name, side : the wheel annotation's name and side
    profile : WheelProfile;  r0 : [m]
    rail : PlacedRail of that side
    y_centre : [m] lateral position of the wheel centre in the track frame (reference pose)
    tread_lateral_radius : ``R_w`` [m]
    conicity : target ``λ``; None: the true pair's (:func:`profile_pair_conicity`)
    flange_s : [m] flank point of the flange geom (the annotation's ``flange``); None: the middle
        of the steepest part of the flank
    """
    if side not in SIDE_SIGN:
        raise NativeModelError(f"wheel {name!r}: side={side!r}; use 'left' or 'right'")
    rail_f, dom = _rail_local(rail, side)
    s0, slope0, lam = profile_pair_conicity(profile, r0, rail, side, y_centre)
    if conicity is not None:
        lam = float(conicity)
    if abs(lam) < CONICITY_ZERO:
        lam = 0.0  # a cylinder: the tread ellipsoid touches at its equator
    if not lam >= 0:
        raise NativeModelError(
            f"wheel {name!r}: the profile pair has conicity {lam:.4g} < 0 at the nominal contact "
            f"s = {s0 * 1e3:.2f} mm; a convex tread ellipsoid cannot reproduce it. fix: give the "
            "target conicity explicitly (native_model(..., conicity=...))"
        )
    y0 = SIDE_SIGN[side] * y_centre + s0
    z0 = float(rail_f(np.array([y0]))[0][0])
    rail_radius, _ = _osculating(rail_f, y0)
    rail_radius = float(np.clip(rail_radius, MIN_RAIL_RADIUS, MAX_RAIL_RADIUS))
    rc = r0 + float(profile.eval(s0)[0])
    r_w = _feasible_lateral_radius(tread_lateral_radius, lam, rail_radius, rc)
    slope_w = lam * (r_w + rail_radius) / r_w
    a, c, off = ellipse_from_contact(rc, slope_w, r_w)
    n = np.array([-slope_w, 1.0]) / math.sqrt(1.0 + slope_w * slope_w)
    rail_centre = np.array([y0, z0]) - rail_radius * n
    kw: dict[str, Any] = {}
    has_flange = bool(getattr(profile, "has_flange", False))
    if has_flange:
        kw = _design_flange(name, profile, r0, rail_f, dom, y_centre * SIDE_SIGN[side], flange_s)
        has_flange = bool(kw)
    return WheelNativeDesign(
        name=name,
        side=side,
        s_contact=s0,
        rolling_radius=rc,
        true_slope=slope0,
        conicity=lam,
        tread_slope=slope_w,
        tread_lateral_radius=float(r_w),
        tread_a=a,
        tread_c=c,
        tread_centre_s=s0 - off,
        rail_radius=rail_radius,
        rail_centre=(float(rail_centre[0]), float(rail_centre[1])),
        rail_contact=(y0, z0),
        has_flange=has_flange,
        **kw,
    )


def _sin2_theta(r_w: float, lam: float, rail_radius: float, rc: float) -> float:
    """``sin²θ`` of (N.1) for the tread slope that gives conicity ``lam`` by (N.2)."""
    t = lam * (r_w + rail_radius) / r_w
    return r_w * t * t / (rc * (1.0 + t * t) ** 1.5)


def _feasible_lateral_radius(r_w: float, lam: float, rail_radius: float, rc: float) -> float:
    """``R_w`` as asked, or smaller so that the ellipse parameter stays below MAX_TREAD_SIN2.

    High conicities (S1002 on UIC60: tan γe ≈ 0.17 at 3 mm) leave no ellipsoid of the asked
    meridian radius (N.1): the radius is lowered until ``sin²θ = MAX_TREAD_SIN2``.
    """
    from scipy.optimize import brentq

    if _sin2_theta(r_w, lam, rail_radius, rc) <= MAX_TREAD_SIN2:
        return float(r_w)
    lo = 1e-3 * r_w
    return float(
        brentq(lambda x: _sin2_theta(x, lam, rail_radius, rc) - MAX_TREAD_SIN2, lo, r_w, xtol=1e-9)
    )


def _design_flange(
    name: str, profile: Any, r0: float, rail_f, dom, y_g: float, flange_s: float | None
) -> dict:
    tip = float(profile.flange_tip_s)
    s = np.arange(tip, 0.0, CONTACT_SCAN_STEP)
    steep = -profile.eval(s)[1]
    ang = np.arctan(steep)
    if ang.max() < math.atan(FLANGE_MIN_SLOPE):
        return {}
    band = s[ang >= ang.max() - FLANGE_SLOPE_BAND]
    s_f = float(0.5 * (band.min() + band.max())) if flange_s is None else float(flange_s)
    k = float(-profile.eval(s_f)[1])
    a_f = r0 + float(profile.eval(tip)[0])
    rho_f = r0 + float(profile.eval(s_f)[0])
    th = math.acos(rho_f / a_f)
    c_f = a_f * math.tan(th) / k
    # The rail point of the same slope on the gauge side of the crown.
    y = np.arange(dom[0], dom[1], CONTACT_SCAN_STEP / 4)
    m1 = rail_f(y)[1]
    gauge_side = y < y_g
    j = np.flatnonzero(gauge_side & (m1 >= k))
    if j.size == 0:
        raise NativeModelError(
            f"wheel {name!r}: the rail surface is nowhere as steep as the flange flank "
            f"(tan = {k:.3g}) on its gauge side; the flange geom has nothing to run against. "
            "fix: use a rail profile that extends down the gauge face"
        )
    y_f = float(y[j.max()])  # the steep point nearest the crown: the gauge corner
    z_f = float(rail_f(np.array([y_f]))[0][0])
    rg, ng = _osculating(rail_f, y_f)
    rg = float(np.clip(rg, MIN_RAIL_RADIUS, MAX_RAIL_RADIUS))
    cg = np.array([y_f, z_f]) - rg * ng
    return dict(
        flange_s=s_f,
        flange_slope=k,
        flange_a=a_f,
        flange_c=c_f,
        flange_centre_s=s_f - c_f * math.sin(th),
        gauge_radius=rg,
        gauge_centre=(float(cg[0]), float(cg[1])),
    )


# -- the model ----------------------------------------------------------------------------------


def _vehicle_spec(vehicle: Any, spec: mujoco.MjSpec | None) -> mujoco.MjSpec:
    if spec is not None:
        return spec
    for attr in ("spec",):
        sp = getattr(vehicle, attr, None)
        if isinstance(sp, mujoco.MjSpec):
            return sp.copy()
    for attr in ("path", "xml_path", "mjcf_path", "model_path", "source"):
        p = getattr(vehicle, attr, None)
        if p is not None and Path(p).is_file():
            return mujoco.MjSpec.from_file(str(p))
    raise NativeModelError(
        f"native_model: cannot find the MJCF of {type(vehicle).__name__}: it has no MjSpec "
        "'spec' and no existing file 'path'. fix: pass spec=mujoco.MjSpec.from_file(...)"
    )


def _add_generated_drive(vehicle: Any, sp: mujoco.MjSpec, m0, d0, *, from_file: bool) -> None:
    """Re-create the driver elements the loader generates for a ``pivot`` drive.

    :func:`wheelrail_mj.mjcf.load_vehicle` adds a driver body and a connect equality to its own
    spec for ``wheelrail:drive mode=pivot``; a spec read again from the file lacks them, and the
    drive callback's joint addresses would not fit. Done with the loader's own function, so the
    elements are the same.
    """
    drive = getattr(vehicle, "drive", None)
    if not from_file or drive is None or getattr(drive, "mode", None) != "pivot":
        return
    from wheelrail_mj import mjcf

    if any(b.name == mjcf.DRIVER_BODY for b in sp.bodies):
        return
    mjcf._add_pivot_driver(Path(vehicle.path), sp, m0, d0, {"site": drive.site})


def _quat_from_mat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).reshape(9))
    return q


def native_model(
    vehicle: Any,
    *,
    condim: int = 3,
    cone: str = "elliptic",
    track_length: float | None = None,
    spec: mujoco.MjSpec | None = None,
    tread_lateral_radius: float = DEFAULT_TREAD_LATERAL_RADIUS,
    conicity: float | None = None,
    flange: bool = True,
    solref: tuple[float, float] | None = None,
    solimp: tuple[float, ...] = DEFAULT_SOLIMP,
    flange_solref: tuple[float, float] | None = None,
    impratio: float | None = None,
    torsional_friction: float = DEFAULT_TORSIONAL_FRICTION,
    rolling_friction: float = DEFAULT_ROLLING_FRICTION,
    chord_tolerance: float = CHORD_TOLERANCE,
    timestep: float | None = None,
    rails: str = "chain",
    solver_tolerance: float | None = SOLVER_TOLERANCE,
) -> NativeModel:
    """Compile ``vehicle`` with native wheel/rail collision geometry (see the module notes).

    Parameters
    ----------
    vehicle : Vehicle
        From :func:`wheelrail_mj.mjcf.load_vehicle`: ``.wheels`` (``name, site, body, side,
        profile, r0, mu``), ``.track`` (:class:`wheelrail_mj.track.Track`) and its MJCF (an
        MjSpec ``.spec`` or a file ``.path``), unless ``spec`` is given.
    condim : 3 (default), 4 or 6; see the module notes for why 3.
    cone : "elliptic" (default) or "pyramidal"; sets the model's ``opt.cone``.
    track_length : [m] rail length; None: the track's length, or 500 m for an endless straight.
    spec : the vehicle's MjSpec to edit (it is modified in place).
    tread_lateral_radius : ``R_w`` [m] of the tread ellipsoids.
    conicity : target conicity for every wheel; None: each wheel's true pair (N.2).
    flange : add the flange ellipsoids and gauge-corner capsules.
    solref : contact solref; None: ``(SOLREF_STEPS · timestep, 1)``.
    solimp : contact solimp.
    flange_solref : solref of the flange contacts; None: as the tread's.
    impratio : the model's ``opt.impratio`` (friction-to-normal impedance ratio); None: unchanged.
    torsional_friction, rolling_friction : [m] used for condim 4 / 6 only.
    chord_tolerance : [m] max chord error of the curved rails.
    timestep : [s] overrides the model's ``opt.timestep``.
    rails : ``"chain"`` (default): static rail capsules, one per rail line on straight track, a
        chain on curves; plain ``mj_step`` runs the model. ``"follow"``: one rail capsule per
        wheel (and flange) on a mocap body, tangent to the rail line at the wheel's local track
        point C (§1.2.2, no chord error, no joints); call ``native.follower.update(data)``
        before every step to move them.
    solver_tolerance : the model's ``opt.tolerance`` (None: unchanged); see SOLVER_TOLERANCE.

    Returns
    -------
    NativeModel
    """
    if rails not in ("chain", "follow"):
        raise NativeModelError(f"native_model: rails={rails!r}; use 'chain' or 'follow'")
    if condim not in (3, 4, 6):
        raise NativeModelError(f"native_model: condim={condim!r}; use 3 (default), 4 or 6")
    cones = {
        "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
    }
    if cone not in cones:
        raise NativeModelError(f"native_model: cone={cone!r}; use 'elliptic' or 'pyramidal'")
    wheels = list(getattr(vehicle, "wheels", ()))
    track = getattr(vehicle, "track", None)
    if not wheels or track is None:
        raise NativeModelError(
            "native_model: the vehicle has no wheels or no track; annotate it with "
            "wheelrail:wheel:* and wheelrail:track (docs/mjcf_annotations.md)"
        )
    sp = _vehicle_spec(vehicle, spec)
    if timestep is not None:
        sp.option.timestep = float(timestep)
    dt = float(sp.option.timestep)
    sp.option.cone = cones[cone]
    if impratio is not None:
        sp.option.impratio = float(impratio)
    if solver_tolerance is not None:
        sp.option.tolerance = float(solver_tolerance)
    if solref is None:
        solref = (SOLREF_STEPS * dt, SOLREF_DAMPRATIO)
    f_solref = solref if flange_solref is None else flange_solref

    # Reference-pose kinematics of the unedited vehicle (the ``home`` keyframe if it has one,
    # as the loader uses): the site frames in their bodies and the wheels' lateral positions.
    m0 = sp.compile()
    d0 = mujoco.MjData(m0)
    home = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    if home >= 0:
        mujoco.mj_resetDataKeyframe(m0, d0, home)
    mujoco.mj_kinematics(m0, d0)
    _add_generated_drive(vehicle, sp, m0, d0, from_file=spec is None)

    wheel_bodies = set()
    designs: list[WheelNativeDesign] = []
    geoms_to_name: list[tuple[str, str]] = []
    wheel_bits: list[tuple[int, int]] = []
    lines = _RailLines()
    design_cache: dict[tuple, WheelNativeDesign] = {}
    pair_params: list[dict] = []
    flange_pair_solref: list[list[float]] = []
    site_ids0: list[int] = []
    for wh in wheels:
        sid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_SITE, wh.site)
        bid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, wh.body)
        if sid < 0 or bid < 0:
            raise NativeModelError(
                f"wheel {wh.name!r}: site {wh.site!r} or body {wh.body!r} not in the model"
            )
        g = d0.site_xpos[sid]
        frame = track.local_frame(g[None, :])
        y_c = float(frame.to_local(g[None, :])[0, 1])
        # Wheels of the same profile, radius and lateral position share one design (a train has
        # many identical wheels; the design's Δr scan costs ~0.3 s).
        fs = getattr(wh, "flange_s", None)
        key = (id(wh.profile), float(wh.r0), wh.side, round(y_c, RAIL_KEY_DIGITS), fs)
        if key not in design_cache:
            design_cache[key] = design_wheel(
                wh.name,
                wh.side,
                wh.profile,
                float(wh.r0),
                track.left if wh.side == "left" else track.right,
                y_c,
                tread_lateral_radius=tread_lateral_radius,
                conicity=conicity,
                flange_s=fs,
            )
        des = dataclasses.replace(design_cache[key], name=wh.name)
        if not flange and des.has_flange:
            des = dataclasses.replace(des, has_flange=False)
        designs.append(des)
        wheel_bodies.add(wh.body)
        # Site frame in the material body's frame at the reference pose.
        Rb = d0.xmat[bid].reshape(3, 3)
        Rs = d0.site_xmat[sid].reshape(3, 3)
        p_sb = Rb.T @ (g - d0.xpos[bid])
        R_sb = Rb.T @ Rs
        quat = _quat_from_mat(R_sb)
        sg = SIDE_SIGN[wh.side]
        body = sp.body(wh.body)
        mu = float(getattr(wh, "mu", 0.3))
        fric = [mu, torsional_friction, rolling_friction]
        common = dict(
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            quat=quat,
            conaffinity=0,
            condim=condim,
            friction=fric,
            priority=1,
            solref=list(solref),
            solimp=list(solimp),
            group=NATIVE_GEOM_GROUP,
            rgba=list(WHEEL_RGBA),
            mass=0.0,
            density=0.0,
        )
        tname = f"native_tread_{wh.name}"
        crown_bit = lines.bit(_crown_key(des))
        body.add_geom(
            name=tname,
            pos=p_sb + R_sb @ np.array([0.0, sg * des.tread_centre_s, 0.0]),
            size=[des.tread_a, des.tread_c, des.tread_a],
            contype=crown_bit if rails == "chain" else 0,
            **common,
        )
        fname = ""
        gauge_bit = 0
        if des.has_flange:
            fname = f"native_flange_{wh.name}"
            gauge_bit = lines.bit(_gauge_key(des))
            body.add_geom(
                name=fname,
                pos=p_sb + R_sb @ np.array([0.0, sg * des.flange_centre_s, 0.0]),
                size=[des.flange_a, des.flange_c, des.flange_a],
                contype=gauge_bit if rails == "chain" else 0,
                **{**common, "solref": list(f_solref)},
            )
        geoms_to_name.append((tname, fname))
        wheel_bits.append((crown_bit, gauge_bit))
        pair_params.append(
            dict(
                condim=condim,
                friction=[mu, mu, torsional_friction, rolling_friction, rolling_friction],
                solref=list(solref),
                solimp=list(solimp),
            )
        )
        flange_pair_solref.append(list(f_solref))
        site_ids0.append(sid)

    # The vehicle's own geoms on the spinning bodies (visual/placeholder wheels) stop colliding.
    disabled_names = []
    native_names = {n for pair in geoms_to_name for n in pair if n}
    for gm in sp.geoms:
        if gm.name in native_names:
            continue
        parent = gm.parent
        if parent is not None and parent.name in wheel_bodies and (gm.contype or gm.conaffinity):
            gm.contype = 0
            gm.conaffinity = 0
            disabled_names.append(gm.name)

    if rails == "chain":
        line_names, chord = _add_rails(sp, track, lines, track_length, chord_tolerance)
    else:
        line_names, follow_rows = _add_follow_rails(
            sp,
            track,
            designs,
            geoms_to_name,
            wheel_bits,
            pair_params,
            flange_pair_solref,
            d0.site_xpos[site_ids0],
        )
        chord = 0.0
    model = sp.compile()

    def gid(n: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) if n else -1

    line_ids = {
        bit: np.array([gid(n) for n in names], dtype=int) for bit, names in line_names.items()
    }
    follower = None
    if rails == "follow":
        mocap = np.array(
            [
                model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)]
                for b, *_ in follow_rows
            ],
            dtype=int,
        )
        follower = RailFollower(
            track=track,
            site_ids=np.array(
                [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, w.site) for w in wheels]
            ),
            wheel=np.array([r[1] for r in follow_rows], dtype=int),
            mocap=mocap,
            y=np.array([r[2] for r in follow_rows]),
            z=np.array([r[3] for r in follow_rows]),
        )
    empty = np.zeros(0, int)
    if rails == "chain":
        tread_rails = [line_ids[cb] for cb, _ in wheel_bits]
        flange_rails = [line_ids[gb] if gb else empty for _, gb in wheel_bits]
    else:  # one capsule per wheel geom
        tread_rails = [np.array([gid(f"native_follow_{d.name}_crown_geom")]) for d in designs]
        flange_rails = [
            np.array([gid(f"native_follow_{d.name}_gauge_geom")]) if d.has_flange else empty
            for d in designs
        ]
    crown: dict[str, np.ndarray] = {}
    gauge: dict[str, np.ndarray] = {}
    for k, des in enumerate(designs):
        for dst, ids in ((crown, tread_rails[k]), (gauge, flange_rails[k])):
            dst[des.side] = np.union1d(dst.get(des.side, empty), ids).astype(int)
    all_rail = np.concatenate([*crown.values(), *gauge.values()]) if crown else empty
    disabled = np.array(
        [gid(n) for n in disabled_names if n] + [-1] * sum(1 for n in disabled_names if not n)
    )
    return NativeModel(
        model=model,
        spec=sp,
        wheel_names=tuple(w.name for w in wheels),
        wheel_geom_ids=np.array([gid(t) for t, _ in geoms_to_name], dtype=int),
        flange_geom_ids=np.array([gid(f) for _, f in geoms_to_name], dtype=int),
        rail_geom_ids=np.sort(all_rail),
        crown_geom_ids=crown,
        gauge_geom_ids=gauge,
        tread_rail_geom_ids=tuple(tread_rails),
        flange_rail_geom_ids=tuple(flange_rails),
        designs=tuple(designs),
        condim=condim,
        cone=cone,
        chord_error=chord,
        disabled_geom_ids=disabled.astype(int),
        follower=follower,
    )


def _crown_key(des: WheelNativeDesign) -> tuple:
    r = RAIL_KEY_DIGITS
    return (
        "crown",
        des.side,
        round(des.rail_centre[0], r),
        round(des.rail_centre[1], r),
        round(des.rail_radius, r),
    )


def _gauge_key(des: WheelNativeDesign) -> tuple:
    r = RAIL_KEY_DIGITS
    return (
        "gauge",
        des.side,
        round(des.gauge_centre[0], r),
        round(des.gauge_centre[1], r),
        round(des.gauge_radius, r),
    )


class _RailLines:
    """The distinct rail capsule lines the wheels need, each with its collision bit."""

    def __init__(self) -> None:
        self.bits: dict[tuple, int] = {}

    def bit(self, key: tuple) -> int:
        if key not in self.bits:
            k = FIRST_NATIVE_BIT + len(self.bits)
            if k > LAST_NATIVE_BIT:
                raise NativeModelError(
                    f"native_model: more than {LAST_NATIVE_BIT - FIRST_NATIVE_BIT + 1} distinct "
                    "rail capsule lines (one per wheel profile, side and crown/gauge corner); "
                    "fix: use fewer distinct wheel profiles or pass conicity=... so the treads "
                    "share rail geometry"
                )
            self.bits[key] = 1 << k
        return self.bits[key]


def _add_rails(sp, track, lines: _RailLines, track_length, chord_tolerance):
    names: dict[int, list[str]] = {}
    length = track_length
    if length is None:
        length = track.length if math.isfinite(track.length) else DEFAULT_STRAIGHT_LENGTH
    s_lo, s_hi = -TRACK_LEAD, float(length)
    straight = bool(getattr(track, "is_straight", False))
    chord = 0.0
    if straight:
        knots = np.array([s_lo, s_hi])
    else:
        # Segment length from the sagitta bound on the tightest curvature met along the track.
        ss = np.linspace(s_lo, s_hi, max(int((s_hi - s_lo) / 0.5), 2))
        kap = np.abs(track.frame_at(ss).curvature)
        kmax = float(kap.max())
        # The outer rail, ~0.75 m further out, has the longer chord: the (1 + κ) factor.
        seg = (
            MAX_SEGMENT_LENGTH
            if kmax == 0
            else min(MAX_SEGMENT_LENGTH, math.sqrt(8.0 * chord_tolerance / (kmax * (1.0 + kmax))))
        )
        n = max(int(math.ceil((s_hi - s_lo) / seg)), 1)
        knots = np.linspace(s_lo, s_hi, n + 1)
    frames = track.frame_at(knots)
    mids = track.frame_at(0.5 * (knots[:-1] + knots[1:])) if not straight else None
    for j, (key, bit) in enumerate(lines.bits.items()):
        kind, side, y_loc, z, radius = key
        sg = SIDE_SIGN[side]
        names[bit] = []
        pts = frames.origin + sg * y_loc * frames.R[:, 1, :] + z * frames.R[:, 2, :]
        if mids is not None:
            # Chord error: the chord's midpoint against the rail line at the mid arc length.
            true_mid = mids.origin + sg * y_loc * mids.R[:, 1, :] + z * mids.R[:, 2, :]
            dev = 0.5 * (pts[:-1] + pts[1:]) - true_mid
            # Only the cross-section components: an along-track offset is no error (at a
            # curvature jump the offset rail's arc length is not the centreline's).
            lat = np.einsum("ij,ij->i", dev, mids.R[:, 1, :])
            ver = np.einsum("ij,ij->i", dev, mids.R[:, 2, :])
            chord = max(chord, float(np.sqrt(lat * lat + ver * ver).max()))
        for i in range(knots.size - 1):  # build-time loop over rail segments
            nm = f"native_rail_{side}_{kind}{j}_{i}"
            sp.worldbody.add_geom(
                name=nm,
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=np.concatenate([pts[i], pts[i + 1]]),
                size=[radius, 0.0, 0.0],
                contype=0,
                conaffinity=bit,
                group=NATIVE_GEOM_GROUP,
                rgba=list(RAIL_RGBA),
            )
            names[bit].append(nm)
    return names, chord
