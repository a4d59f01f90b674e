"""The human-arm generator against de Leva (1996) and the clinical ranges of motion."""

import math

import mujoco
import numpy as np
import pytest

from exoctl import ModelError, models

# de Leva (1996) Table 4, typed here independently of the generator.
MASS_FRACTIONS = {
    "male": {"upper_arm": 0.0271, "forearm": 0.0162, "hand": 0.0061},
    "female": {"upper_arm": 0.0255, "forearm": 0.0138, "hand": 0.0056},
}
RANGES_DEG = {
    "shoulder_abduction": (-30, 180),
    "shoulder_flexion": (-50, 180),
    "shoulder_rotation": (-90, 70),
    "elbow_flexion": (0, 150),
    "forearm_pronation": (-80, 80),
    "wrist_flexion": (-70, 80),
    "wrist_deviation": (-30, 20),
}


def load_arm(tmp_path, **kwargs):
    path = models.write_human_arm(models.HumanArmParams(**kwargs), tmp_path / "arm.xml")
    return models.load(path)


@pytest.mark.parametrize("sex", ["male", "female"])
def test_segment_masses_are_de_leva_fractions(tmp_path, sex):
    arm = load_arm(tmp_path, height_m=1.80, mass_kg=82.0, sex=sex)
    m = arm.mj_model
    for segment, fraction in MASS_FRACTIONS[sex].items():
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, segment)
        assert m.body_mass[body] == pytest.approx(fraction * 82.0, rel=1e-15)
    assert arm.total_mass == pytest.approx(sum(MASS_FRACTIONS[sex].values()) * 82.0, rel=1e-14)


def test_male_upper_arm_geometry_by_hand(tmp_path):
    # 1741 mm stature -> 281.7 mm upper arm; COM at 57.72 %, longitudinal radius 15.8 %.
    arm = load_arm(tmp_path, height_m=1.741, mass_kg=73.0)
    m = arm.mj_model
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "forearm")
    assert m.body_pos[body][2] == pytest.approx(-0.2817, abs=1e-12)
    upper = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "upper_arm")
    assert m.body_ipos[upper][2] == pytest.approx(-0.5772 * 0.2817, abs=1e-12)
    mass = 0.0271 * 73.0
    np.testing.assert_allclose(
        m.body_inertia[upper],
        [mass * (0.285 * 0.2817) ** 2, mass * (0.269 * 0.2817) ** 2, mass * (0.158 * 0.2817) ** 2],
        rtol=1e-12,
    )


def test_lengths_scale_with_height(tmp_path):
    short = models.HumanArmParams(height_m=1.5, mass_kg=60)
    tall = models.HumanArmParams(height_m=1.9, mass_kg=60)
    for segment in ("upper_arm", "forearm", "hand"):
        assert tall.segment_length(segment) / short.segment_length(segment) == pytest.approx(
            1.9 / 1.5
        )


def test_joint_ranges_are_the_clinical_ranges(tmp_path):
    arm = load_arm(tmp_path, height_m=1.7, mass_kg=65, sex="female")
    assert [j.name for j in arm.joints] == list(RANGES_DEG)
    for joint in arm.joints:
        lo, hi = RANGES_DEG[joint.name]
        assert joint.range == pytest.approx((math.radians(lo), math.radians(hi)), abs=1e-15)
        assert not joint.actuated


def test_joint_limits_hold_under_load(tmp_path):
    """Pushed past either end of its range by 2 N m, each joint stops within 0.02 rad of it."""
    arm = load_arm(tmp_path, height_m=1.75, mass_kg=75, joint_damping=0.5)
    m = arm.mj_model
    m.opt.gravity[:] = 0.0
    for joint in arm.joints:
        for sign, bound in ((-1.0, joint.range[0]), (1.0, joint.range[1])):
            data = mujoco.MjData(m)
            peak = 0.0
            for _ in range(3000):
                data.qfrc_applied[joint.dof_index] = sign * 2.0
                mujoco.mj_step(m, data)
                peak = max(peak, sign * (data.qpos[joint.qpos_index] - bound))
            assert data.qpos[joint.qpos_index] == pytest.approx(bound, abs=0.02), joint.name
            assert peak < 0.02, joint.name


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"height_m": 0.0, "mass_kg": 70}, r"height_m must be a number in \[0.5, 2.5\], got 0.0"),
        ({"height_m": 1.7, "mass_kg": float("nan")}, "mass_kg must be a number"),
        ({"height_m": 1.7, "mass_kg": 70, "sex": "m"}, "sex must be one of male, female, got 'm'"),
        ({"height_m": 1.7, "mass_kg": 70, "joint_damping": -1}, "joint_damping must be"),
    ],
)
def test_bad_parameters(kwargs, message):
    with pytest.raises(ModelError, match=message):
        models.HumanArmParams(**kwargs)
