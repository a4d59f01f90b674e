"""Robot and human-arm models: one MJCF or URDF file per robot, compiled by MuJoCo; the
controllers' pinocchio model is built from MuJoCo's compiled model.

``load(name_or_path)`` accepts a shipped model name (``shipped()``) or any MJCF or URDF path and
returns a :class:`RobotModel`. Nothing downstream is wired to a particular robot: joints, frames,
sensors and limits all come from the file.
"""

from exoctl.models.human_arm import HumanArmParams, human_arm_mjcf, write_human_arm
from exoctl.models.robot import Joint, RobotModel, SafetyModel, Sensor, load, shipped

__all__ = [
    "HumanArmParams",
    "Joint",
    "RobotModel",
    "SafetyModel",
    "Sensor",
    "human_arm_mjcf",
    "load",
    "shipped",
    "write_human_arm",
]
