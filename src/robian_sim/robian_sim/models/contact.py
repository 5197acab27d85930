"""Distributed spring-damper foot contact mapped to MuJoCo's soft contacts.

Each sole carries a grid of contact spheres; each sphere-ground contact is meant to
be a linear spring-damper of stiffness K [N/m] and damping B [N s/m] in the normal
direction (paper section II, ref. [8]), the values of the parameter file's
``contact`` section. MuJoCo does not apply a force law: it solves for constraint
forces whose *reference acceleration* is a_ref = -b v - k d r (MuJoCo
documentation, Computation > Soft constraints; r the penetration, v its rate, d
the impedance from solimp). With a negative solref = (-k', -b') it takes
k = k' / dmax^2 and b = b' / dmax (XML reference, solref), so with a constant
impedance d (solimp = (d, d, ...)) the constraint-space dynamics of one contact
with inverse effective mass w [1/kg] (MuJoCo's diagonal approximation of
J M^-1 J', which for a contact is the translational ``body_invweight0`` of the
body carrying the sphere) become

    (1 / (w (1 - d))) r'' = W - (k' / (w (1 - d))) r - (b' / (w (1 - d))) r'

where W is the load pushing the contact in (MuJoCo's regulariser R = (1-d)/d w
absorbs the fraction d of W into the constraint). This is a spring-damper with

    K = k' / (w (1 - d)),   B = b' / (w (1 - d)),

acting on an apparent inertia 1 / (w (1 - d)). So contact_solref takes
k' = K w (1 - d), b' = B w (1 - d): the static sinkage under a load F is F / K
exactly (tested: m g / (N K) standing on N points), and the damping is B; the
only artefact is the inflated apparent inertia of the contact itself, which
slows impacts but not quasi-static stance. That inflation is why the impedance is
moderate (0.5 in the parameter file: twice the contact's real effective mass): with
MuJoCo's usual d = 0.9-0.95 the contact behaves as a 10-20 times heavier, lightly
damped mass and the feet bounce after touch-down (seen: a 0.5 mm drop made robian16
bounce and slide 8 cm); a smaller d makes MuJoCo's soft contact tend to a plain
penalty spring. The friction rows share the regulariser (divided by the option
impratio), so a larger impratio keeps the tangential creep under load small. The
contact's own natural frequency is
sqrt(k') [rad/s]; docs/architecture.md, 'Contact model' asks for a time constant of at least two
physics steps, checked here (1 / sqrt(k') >= 2 dt).

The parameter file's stiffness K and damping B are the reference body's (REFERENCE_MASS_KG,
the shipped 25 kg); another body's contact points take K and B times body_scale(M) = M /
REFERENCE_MASS_KG. Why in proportion to the mass, and to nothing else: the de Leva masses
are fixed fractions of M, so a foot sphere's inverse weight w is exactly proportional to
1 / M (measured: w M is the same to the last digit at every body of the 40-sample sweep,
whatever the height), and k' = K w (1 - d) is then the same at every body. So is everything
the contact's dynamics depend on: its time constant 1 / sqrt(k') (on human25's toe points,
the fastest, 2.04 ms at every body, against the bound of 2 physics steps), its static
sinkage M g / (N K) (0.20 mm), and with B scaled alike its damping ratio B / (2 sqrt(K m)).
A fixed K made the contact a mass-normalised spring sqrt(25 / M) times as fast: under 2
steps below 24 kg (refused: 4 of the 40 bodies of the sweep, 20-23 kg) and 4.4 times as
soft at 110 kg (0.9 mm sinkage). A sole material's law (K in proportion to the contact
area, H^2, for the same sole) or a SLIP leg's relative stiffness K L / (M g) held constant
(Farley, Glasheen and McMahon 1993, J Exp Biol 185:71-86: K in proportion to M / H) leaves
1 / sqrt(k') in proportion to sqrt(M / K), i.e. to sqrt(BMI) or sqrt(H): with the reference
body 2 % above the bound, the slim (BMI 15: 0.85 x 2.04 = 1.74 ms) or the short bodies of
the sweep drop below 2 steps (sqrt(1.0 / 1.1) x 2.04 = 1.95 ms at 1.0 m). The sinkage the
spring gives is in any case a fraction of a millimetre, far below anything the gait sees;
what the model must keep is a contact that MuJoCo integrates alike at every body.
"""

from __future__ import annotations

import math

from robian_sim.params import REFERENCE_MASS_KG, ParameterError

#: solimp width [m] and the sigmoid's midpoint and power (unused with dmin = dmax,
#: given for completeness of the 5-vector).
SOLIMP_WIDTH = 0.001


def body_scale(body_mass: float) -> float:
    """The factor [-] on the parameter file's contact stiffness and damping for a body of
    body_mass [kg]: body_mass / REFERENCE_MASS_KG (params: the shipped 25 kg, whose values the
    file gives; exactly 1 there, so that its models and bags stay bit for bit as they were;
    the module docstring says why the mass).
    ParameterError for a mass that is not a positive finite number."""
    if not (math.isfinite(body_mass) and body_mass > 0):
        raise ParameterError(f"body mass {body_mass:g} kg must be a positive finite number")
    return body_mass / REFERENCE_MASS_KG


def contact_solref(
    stiffness: float,
    damping: float,
    invweight: float,
    impedance: float,
    timestep: float,
    scale: float = 1.0,
) -> tuple[list[float], list[float]]:
    """MuJoCo (solref, solimp) of a contact point with physical stiffness and damping.

    stiffness: K [N/m]; damping: B [N s/m]; invweight: translational inverse weight
    [1/kg] of the body carrying the contact geom (MjModel.body_invweight0[body, 0]);
    impedance: d in (0, 1), constant; timestep: physics step [s], to check that the
    contact's time constant 1/sqrt(k') is at least 2 steps; scale: the body's factor on
    stiffness and damping (body_scale; 1: they are the point's own). Returns
    (solref = [-k', -b'], solimp = [d, d, width, 0.5, 2]) of the point's K = scale x stiffness
    and B = scale x damping; see the module docstring. ParameterError names a bad value and
    its allowed range (for a stiffness too high, the file's value at this body's scale).
    """
    if not stiffness > 0:
        raise ParameterError(f"contact.stiffness = {stiffness} N/m must be > 0")
    if not damping >= 0:
        raise ParameterError(f"contact.damping = {damping} N s/m must be >= 0")
    if not 0.0 < impedance < 1.0:
        raise ParameterError(f"contact.impedance = {impedance} is outside (0, 1)")
    if not invweight > 0:
        raise ParameterError(f"contact body inverse weight {invweight} 1/kg must be > 0")
    if not (math.isfinite(scale) and scale > 0):
        raise ParameterError(f"contact body scale {scale} must be a positive finite number")
    # scale 1 multiplies by 1.0: the shipped body's solref is the same float as before
    norm = invweight * (1.0 - impedance)
    k = stiffness * scale * norm
    b = damping * scale * norm
    tau = 1.0 / math.sqrt(k)
    if tau < 2.0 * timestep:
        at = "" if scale == 1.0 else f" (x{scale:.4g} for this body's mass)"
        raise ParameterError(
            f"contact.stiffness = {stiffness:g} N/m{at} gives a contact time "
            f"constant of {tau * 1e3:.3f} ms < 2 timesteps ({2e3 * timestep:.3f} ms); "
            f"allowed: stiffness <= {1.0 / (4 * timestep**2 * norm * scale):.4g} N/m"
        )
    return [-k, -b], [impedance, impedance, SOLIMP_WIDTH, 0.5, 2.0]


def physical_stiffness(solref: list[float], solimp: list[float], invweight: float) -> float:
    """Inverse of contact_solref for the stiffness: K [N/m] of a (negative) solref."""
    return -solref[0] / (invweight * (1.0 - solimp[1]))
