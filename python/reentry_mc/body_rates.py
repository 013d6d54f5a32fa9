"""Body rates in the model's frames and in a gyro's: the rotation between them and the
quantities that do not depend on it (docs/flights.md, "What is compared and why").

Both models report the spin p about the body axis x (from the nose aft) and two transverse
rates (q, r) resolved in a frame that shares the body's x axis but is rolled from the body
about it (docs/model.md section 7, docs/six_dof.md "Mapping"):

- the 7-state model's aeroballistic frame P does not roll (Eq. 9); the body is rolled from
  it by phi_b (Eq. 10, dphi_b/dt = p): the frame roll is **phi_b**;
- the 6-DOF model resolves q, r in the plane of the total angle of attack, rolled from the
  body by the aerodynamic roll angle phi_a = phi + phi_b (its histories hold phi =
  phi_a - phi_b): the frame roll is **phi + phi_b**.

A frame rolled by ``roll`` from the body has y = (0, cos(roll), -sin(roll)) and z = (0, sin(roll),
cos(roll)) in body axes (``AeroAngles`` in crates/reentry_core/src/dynamics/aero_angles.rs), so
a strapdown gyro, fixed in the body, reads

    q_b = q cos(roll) + r sin(roll),   r_b = -q sin(roll) + r cos(roll)

(:func:`body_rates`). A rotation about x changes neither p nor the length of (q, r): the
spin p (and |p|), the transverse rate sqrt(q^2 + r^2) and the total rate sqrt(p^2 + q^2 +
r^2) are the same in every one of these frames (:func:`frame_free_rates`), and they are
the quantities a flight is compared in.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FRAME_FREE", "FRAME_FREE_UNITS", "FRAME_ROLL", "body_rates", "frame_free_rates", "frame_roll_deg"]

#: The frame-free quantities, in the order of every table: the spin (signed: its sense is
#: the body's, the same in every frame), its magnitude, the transverse rate, the total rate.
FRAME_FREE = ("p_dps", "abs_p_dps", "transverse_dps", "omega_dps")
#: Their units.
FRAME_FREE_UNITS = {k: "deg/s" for k in FRAME_FREE}
#: How each model's frame is rolled from the body, in terms of a history's angles:
#: ``"phib"`` (phi_b) or ``"phi+phib"`` (phi + phi_b).
FRAME_ROLL = {"7state": "phib", "6dof-fixed-paper": "phib", "6dof": "phi+phib", "6dof-fixed": "phi+phib"}


def frame_free_rates(p, q, r) -> dict[str, np.ndarray]:
    """The quantities of :data:`FRAME_FREE` from the rates (p, q, r) of any frame that shares
    the body's x axis (arrays or numbers, deg/s): ``p_dps`` = p, ``abs_p_dps`` = |p|,
    ``transverse_dps`` = sqrt(q^2 + r^2), ``omega_dps`` = sqrt(p^2 + q^2 + r^2)."""
    p, q, r = (np.asarray(x, dtype=np.float64) for x in (p, q, r))
    return {
        "p_dps": p,
        "abs_p_dps": np.abs(p),
        "transverse_dps": np.hypot(q, r),
        "omega_dps": np.sqrt(p * p + q * q + r * r),
    }


def body_rates(q, r, roll_rad):
    """The body-axis rates (q_b, r_b) a gyro reads, from the rates (q, r) of a frame rolled by
    ``roll_rad`` from the body (module documentation); p is the same in both."""
    q, r, roll = (np.asarray(x, dtype=np.float64) for x in (q, r, roll_rad))
    c, s = np.cos(roll), np.sin(roll)
    return q * c + r * s, -q * s + r * c


def frame_roll_deg(history, model: str) -> np.ndarray:
    """The roll of ``model``'s rate frame from the body at each row of a history (``phib_deg``,
    and ``phi_deg`` for the 6-DOF models), deg (:data:`FRAME_ROLL`)."""
    if model not in FRAME_ROLL:
        raise ValueError(f"invalid model: {model!r} (allowed: {', '.join(FRAME_ROLL)})")
    roll = np.asarray(history["phib_deg"], dtype=np.float64)
    if FRAME_ROLL[model] == "phi+phib":
        roll = roll + np.asarray(history["phi_deg"], dtype=np.float64)
    return roll
