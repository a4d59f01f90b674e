"""A human right arm in MJCF, scaled by body height and mass from de Leva's segment parameters.

Segments: upper arm, forearm, hand. Joints (7): 3-DOF shoulder, elbow, forearm rotation, 2-DOF
wrist, with the same frames and sign conventions as the EXO-UL7 model: origin at the shoulder
centre, x anterior, y left (medial), z up; zero configuration with the arm hanging, elbow
straight, palm facing the body; positive angles are abduction, flexion, internal rotation,
elbow flexion, pronation, wrist flexion and radial deviation.

Sources (see ../shared/REFERENCE.md):
  [S] de Leva (1996), adjustments to Zatsiorsky-Seluyanov's segment inertia parameters, Table 4:
      mass fraction of body mass, centre of mass from the proximal joint and radii of gyration
      (sagittal, transverse, longitudinal) as fractions of segment length. Male and female.
  [S] segment lengths of the same table (mean stature 1741 mm male, 1735 mm female): upper arm
      281.7 / 275.1 mm, forearm 268.9 / 264.3 mm, hand (wrist centre to third metacarpale)
      86.2 / 78.0 mm; scaled in proportion to height. These lengths and the female centres of
      mass and radii are quoted from de Leva's table; REFERENCE.md lists only the male values
      and the female mass fractions.
  [E] shoulder adduction (30 deg) is not in REFERENCE.md's ranges of motion; the other ranges
      are REFERENCE.md's clinical ranges. The end stops are stiff (MuJoCo solreflimit 5 ms) so
      that the ranges hold against the torques of the simulation.
Inertia axes: the sagittal radius is about the anterior-posterior axis (x), the transverse
radius about the medial-lateral axis (y), the longitudinal radius about the segment axis (z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from exoctl.errors import ModelError
from exoctl.files import replaced_atomically


@dataclass(frozen=True)
class Segment:
    mass_fraction: float
    length_fraction: float  # of body height
    com_fraction: float  # from the proximal joint, of segment length
    radii: tuple[float, float, float]  # sagittal, transverse, longitudinal, of segment length


def _segment(mass, length_mm, stature_mm, com, radii):
    return Segment(mass, length_mm / stature_mm, com, radii)


DE_LEVA = {
    "male": {
        "upper_arm": _segment(0.0271, 281.7, 1741.0, 0.5772, (0.285, 0.269, 0.158)),
        "forearm": _segment(0.0162, 268.9, 1741.0, 0.4574, (0.276, 0.265, 0.121)),
        "hand": _segment(0.0061, 86.2, 1741.0, 0.7900, (0.628, 0.513, 0.401)),
    },
    "female": {
        "upper_arm": _segment(0.0255, 275.1, 1735.0, 0.5754, (0.278, 0.260, 0.148)),
        "forearm": _segment(0.0138, 264.3, 1735.0, 0.4559, (0.261, 0.257, 0.094)),
        "hand": _segment(0.0056, 78.0, 1735.0, 0.7474, (0.531, 0.454, 0.335)),
    },
}

_DEG = math.pi / 180.0

#: Joint name -> (parent segment, axis, range in degrees). Clinical ranges, REFERENCE.md.
JOINTS = {
    "shoulder_abduction": ("upper_arm", (-1, 0, 0), (-30.0, 180.0)),
    "shoulder_flexion": ("upper_arm", (0, -1, 0), (-50.0, 180.0)),
    "shoulder_rotation": ("upper_arm", (0, 0, 1), (-90.0, 70.0)),
    "elbow_flexion": ("forearm", (0, -1, 0), (0.0, 150.0)),
    "forearm_pronation": ("forearm", (0, 0, 1), (-80.0, 80.0)),
    "wrist_flexion": ("hand", (1, 0, 0), (-70.0, 80.0)),
    "wrist_deviation": ("hand", (0, -1, 0), (-30.0, 20.0)),
}

#: Where a cuff or handle holds each segment, as a fraction of its length from the proximal joint.
ATTACHMENTS = {
    "upper_arm": ("upper_arm_cuff", 0.57),
    "forearm": ("forearm_cuff", 0.74),
    "hand": ("hand_grip", 1.0),
}

_RADIUS = {"upper_arm": 0.045, "forearm": 0.035, "hand": 0.025}  # display only


@dataclass(frozen=True)
class HumanArmParams:
    """Body size and passive joint properties of the generated arm.

    Attributes
    ----------
    height_m : float
        Body height, m (0.5-2.5).
    mass_kg : float
        Body mass, kg (10-300).
    sex : {"male", "female"}
    joint_stiffness : float
        Passive stiffness of every joint about its zero, N m/rad (>= 0).
    joint_damping : float
        Passive viscous damping of every joint, N m s/rad (>= 0).
    """

    height_m: float
    mass_kg: float
    sex: str = "male"
    joint_stiffness: float = 0.0
    joint_damping: float = 0.0

    def __post_init__(self):
        if self.sex not in DE_LEVA:
            raise ModelError(f"sex must be one of {', '.join(DE_LEVA)}, got '{self.sex}'")
        _check_range("height_m", self.height_m, 0.5, 2.5)
        _check_range("mass_kg", self.mass_kg, 10.0, 300.0)
        _check_range("joint_stiffness", self.joint_stiffness, 0.0, 1e4)
        _check_range("joint_damping", self.joint_damping, 0.0, 1e3)

    def segment_length(self, segment: str) -> float:
        return DE_LEVA[self.sex][segment].length_fraction * self.height_m

    def segment_mass(self, segment: str) -> float:
        return DE_LEVA[self.sex][segment].mass_fraction * self.mass_kg

    def segment_inertia(self, segment: str) -> tuple[float, float, float]:
        """Principal moments about the centre of mass (x, y, z), kg m^2."""
        seg = DE_LEVA[self.sex][segment]
        length, mass = self.segment_length(segment), self.segment_mass(segment)
        return tuple(mass * (r * length) ** 2 for r in seg.radii)


def _check_range(name: str, value: float, low: float, high: float) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or not low <= value <= high:
        raise ModelError(f"{name} must be a number in [{low:g}, {high:g}], got {value!r}")


def _f(x: float) -> str:
    return repr(float(x))


def human_arm_mjcf(params: HumanArmParams) -> str:
    """MJCF text of the arm; the shoulder centre is at the origin of its parent frame."""
    seg = DE_LEVA[params.sex]
    body_xml = []
    close = []
    offset = 0.0  # z of the proximal joint of the current segment in its parent body
    for segment in ("upper_arm", "forearm", "hand"):
        length = params.segment_length(segment)
        mass = params.segment_mass(segment)
        ixx, iyy, izz = params.segment_inertia(segment)
        com = seg[segment].com_fraction * length
        site, site_fraction = ATTACHMENTS[segment]
        joints = [
            f'<joint name="{name}" axis="{" ".join(str(a) for a in axis)}" '
            f'range="{_f(lo * _DEG)} {_f(hi * _DEG)}"/>'
            for name, (parent, axis, (lo, hi)) in JOINTS.items()
            if parent == segment
        ]
        body_xml.append(
            f'<body name="{segment}" pos="0 0 {_f(-offset)}">\n'
            + "\n".join(joints)
            + f'\n<inertial pos="0 0 {_f(-com)}" mass="{_f(mass)}" '
            f'diaginertia="{_f(ixx)} {_f(iyy)} {_f(izz)}"/>\n'
            f'<geom type="capsule" fromto="0 0 0 0 0 {_f(-length)}" size="{_RADIUS[segment]}"/>\n'
            f'<site name="{site}" pos="0 0 {_f(-site_fraction * length)}" size="0.01"/>'
        )
        close.append("</body>")
        offset = length
    return f"""<!-- Human right arm: {params.sex}, height {params.height_m:g} m, mass {params.mass_kg:g} kg.
     Generated by exoctl from de Leva (1996) segment parameters; see exoctl/models/human_arm.py. -->
<mujoco model="human-arm">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.85 0.7 0.6 1"/>
    <joint limited="true" solreflimit="0.005 1" stiffness="{_f(params.joint_stiffness)}" damping="{_f(params.joint_damping)}"/>
  </default>
  <worldbody>
{chr(10).join(body_xml)}
{"".join(close)}
  </worldbody>
</mujoco>
"""  # noqa: E501 (the MJCF lines, kept as written to the file)


def write_human_arm(params: HumanArmParams, path: str | Path) -> Path:
    """Write the arm's MJCF to ``path`` atomically (a partial file never replaces a good one)."""
    path = Path(path)
    text = human_arm_mjcf(params)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise ModelError(f"cannot write '{path}': folder '{directory}' does not exist")
    with replaced_atomically(path) as tmp:
        tmp.write_text(text)
    return path
