"""Arm IK: Pinocchio agrees with the Drake plant, reaches targets with the gripper down,
reports what it cannot reach."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from sp_drake.errors import ConfigError
from sp_drake.planning.arm_ik import APPROACH_AXIS, GRIPPER_DOWN, JOINTS, ArmIK, IKConfig
from sp_drake.sim.robot.stretch import add_stretch


@pytest.fixture(scope="module")
def ik():
    return ArmIK()


@pytest.fixture(scope="module")
def drake_stretch():
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="sap")
    plant, scene_graph = AddMultibodyPlant(config, builder)
    stretch = add_stretch(plant, scene_graph)
    plant.Finalize()
    return plant, plant.CreateDefaultContext(), stretch


def random_joints(ik, rng, *, wrist_down):
    """Joints inside the limits (1 cm / 0.01 rad in), the wrist down or anywhere."""
    lower, upper = ik.lower + 0.01, ik.upper - 0.01
    joints = dict(zip(JOINTS, rng.uniform(lower, upper)))
    if wrist_down:
        joints.update(GRIPPER_DOWN, joint_wrist_yaw=rng.uniform(-0.5, 0.5))
    return joints


def test_limits_come_from_the_urdf(ik):
    limits = ik.limits()
    assert limits["joint_lift"] == pytest.approx((0.0, 1.1))
    assert limits["arm"] == pytest.approx((0.0, 0.52))
    assert limits["joint_wrist_pitch"][0] <= GRIPPER_DOWN["joint_wrist_pitch"]


def test_forward_kinematics_agree_with_drake(ik, drake_stretch):
    plant, context, stretch = drake_stretch
    base = plant.GetFrameByName("base_link", stretch.model)
    rng = np.random.default_rng(3)
    for _ in range(5):
        joints = random_joints(ik, rng, wrist_down=False)
        # The base pose must not matter: positions are in the base frame.
        base_pose = dict(zip(("joint_base_x", "joint_base_y", "joint_base_theta"),
                             rng.uniform(-1, 1, 3)))  # fmt: skip
        stretch.set_pose(plant, context, {**joints, **base_pose})
        X_BG = plant.CalcRelativeTransform(context, base, stretch.grasp_frame)
        np.testing.assert_allclose(ik.forward(joints), X_BG.translation(), atol=1e-3)
        np.testing.assert_allclose(
            ik.approach(joints), X_BG.rotation().matrix() @ APPROACH_AXIS, atol=1e-3
        )


def test_gripper_down_points_the_approach_axis_down(ik):
    for lift, arm, yaw in [(0.2, 0.0, 0.0), (0.9, 0.5, 1.0), (0.5, 0.3, -1.2)]:
        joints = {**GRIPPER_DOWN, "joint_lift": lift, "arm": arm, "joint_wrist_yaw": yaw}
        assert ik.approach(joints) @ [0, 0, -1] > np.cos(np.radians(0.1))
    # Level pitch points the gripper out along the arm, the base's -y.
    np.testing.assert_allclose(ik.approach({}), [0, -1, 0], atol=1e-3)


def test_reaches_random_targets_with_the_gripper_down(ik):
    rng = np.random.default_rng(11)
    for _ in range(10):
        target = ik.forward(random_joints(ik, rng, wrist_down=True))
        result = ik.solve(target)
        assert result.success and result.reason == "ok", result.reason
        assert result.error <= ik.config.tolerance
        np.testing.assert_allclose(ik.forward(result.joints), target, atol=ik.config.tolerance)
        solved = np.array([result.joints[name] for name in JOINTS])
        assert np.all(solved >= ik.lower) and np.all(solved <= ik.upper)
        down = ik.approach(result.joints) @ [0, 0, -1]
        assert down > np.cos(np.radians(3.0))


def test_free_wrist_reaches_targets_of_any_wrist_pose(ik):
    rng = np.random.default_rng(5)
    for _ in range(10):
        target = ik.forward(random_joints(ik, rng, wrist_down=False))
        result = ik.solve(target, wrist="free")
        assert result.success, result.reason
        np.testing.assert_allclose(ik.forward(result.joints), target, atol=ik.config.tolerance)


def test_initial_guess_is_used_and_solves_are_repeatable(ik):
    joints = {**GRIPPER_DOWN, "joint_lift": 0.7, "arm": 0.3}
    target = ik.forward(joints)
    seeded = ik.solve(target, initial=joints)
    assert seeded.success and seeded.iterations == 1
    assert ik.solve(target + 0.05).joints == ik.solve(target + 0.05).joints


@pytest.mark.parametrize("target", [[0.0, -2.0, 0.5], [0.0, -0.4, 1.8], [1.5, 0.0, 0.5]])
def test_unreachable_target_is_reported_not_raised(ik, target):
    result = ik.solve(np.array(target))
    assert not result.success
    assert result.reason.startswith("unreachable")
    assert result.error > ik.config.tolerance
    assert result.starts == ik.config.restarts + 1
    solved = np.array([result.joints[name] for name in JOINTS])
    assert np.all(solved >= ik.lower) and np.all(solved <= ik.upper)


def test_bad_input_raises_config_error(ik):
    with pytest.raises(ConfigError, match="target"):
        ik.solve([0.0, 1.0])
    with pytest.raises(ConfigError, match="target"):
        ik.solve([0.0, np.nan, 0.5])
    with pytest.raises(ConfigError, match="unknown arm joints"):
        ik.forward({"joint_elbow": 1.0})
    with pytest.raises(ConfigError, match="IKConfig"):
        ArmIK(IKConfig(tolerance=0.0))


def test_level_wrist_and_narrowed_yaw(ik):
    from sp_drake.planning.arm_ik import GRIPPER_LEVEL

    rng = np.random.default_rng(3)
    for _ in range(5):
        joints = {**GRIPPER_LEVEL, "joint_lift": rng.uniform(0.3, 1.0),
                  "arm": rng.uniform(0.05, 0.45), "joint_wrist_yaw": rng.uniform(-0.8, 0.8)}
        result = ik.solve(ik.forward(joints), wrist="level",
                          limits={"joint_wrist_yaw": (-1.0, 1.0)})
        assert result.success, result.reason
        assert result.joints["joint_wrist_pitch"] == GRIPPER_LEVEL["joint_wrist_pitch"]
        assert -1.0 <= result.joints["joint_wrist_yaw"] <= 1.0
    # Folded back over the base the grasp centre is at +y: out of reach with yaw near 0.
    folded = ik.forward({**GRIPPER_LEVEL, "joint_lift": 0.8, "joint_wrist_yaw": 3.1})
    assert not ik.solve(folded, wrist="level", limits={"joint_wrist_yaw": (-1.0, 1.0)}).success
    with pytest.raises(ConfigError):
        ik.solve(folded, limits={"elbow": (0.0, 1.0)})
