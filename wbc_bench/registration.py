"""Registration of the ``wbc_bench/<Category>-v0`` Gymnasium ids (data only, no imports).

Time limits are handled by the envs themselves (``episode_seconds``), since an action
lasts 1 ms (torque mode) or 20 ms (pd mode); hence no ``max_episode_steps`` here.
"""

from __future__ import annotations

import gymnasium as gym

#: id -> (entry point, one-line description)
ENVS: dict[str, tuple[str, str]] = {
    "wbc_bench/Stand-v0": ("wbc_bench.envs.stand:StandEnv", "quiet stance on rigid level ground (EUROBENCH static balance)"),
    "wbc_bench/Push-v0": ("wbc_bench.envs.push:PushEnv", "impulsive pushes on pelvis/torso (EUROBENCH DYSTURBANCE / BenchBalance)"),
    "wbc_bench/PlatformTilt-v0": ("wbc_bench.envs.platform_tilt:PlatformTiltEnv", "platform tilting under both feet: sine/step/ramp (EUROBENCH BEAT / COMTEST)"),
    "wbc_bench/PlatformTranslation-v0": ("wbc_bench.envs.platform_translation:PlatformTranslationEnv", "platform translating under both feet: sine/step/ramp (EUROBENCH BEAT / COMTEST)"),
    "wbc_bench/Slope-v0": ("wbc_bench.envs.slope:SlopeEnv", "stance on an inclined rigid plane (EUROBENCH surface inclination)"),
    "wbc_bench/RoughTerrain-v0": ("wbc_bench.envs.rough_terrain:RoughTerrainEnv", "stance on seeded random height blocks (EUROBENCH irregular terrain)"),
    "wbc_bench/Ridge-v0": ("wbc_bench.envs.ridge:RidgeEnv", "feet on two inward-inclined low-friction surfaces: needs internal stress (thesis Fig. 3.3)"),
}
ENVS["wbc_bench/CoMTracking-v0"] = (
    "wbc_bench.envs.com_tracking:CoMTrackingEnv",
    "track a lateral CoM sinusoid with ramped amplitude (thesis E4: MCB vs MCB+)")
# Category envs of issue [C] are added below as they land.
ENVS["wbc_bench/CompliantMat-v0"] = (
    "wbc_bench.envs.compliant_mat:CompliantMatEnv",
    "stance on soft gym mats (foam tile bed), optional kick from the left (thesis E3, E6)")
ENVS["wbc_bench/Rocker-v0"] = (
    "wbc_bench.envs.rocker:RockerEnv",
    "seesaw: board on a hinge under the left foot / both feet, passive or flipped (thesis E5)")
ENVS["wbc_bench/BodySwayPlatform-v0"] = (
    "wbc_bench.envs.body_sway:BodySwayPlatformEnv",
    "platform pitch servoed to the robot's body sway (EUROBENCH body-sway referenced; open challenge)")
ENVS["wbc_bench/TablePush-v0"] = (
    "wbc_bench.envs.table_push:TablePushEnv",
    "push a heavy table forward with both hands, hand setpoints +25 cm (thesis E9; high-force interaction)")
ENVS["wbc_bench/BoxLift-v0"] = (
    "wbc_bench.envs.box_lift:BoxLiftEnv",
    "carry a box with both hands: lift it from a table (E2) or take it over from a human (E8); bearing weight")
ENVS["wbc_bench/HandSupport-v0"] = (
    "wbc_bench.envs.hand_support:HandSupportEnv",
    "contact switching: right hand to support, lift the right foot, balance on left foot + hand (thesis E10)")
ENVS["wbc_bench/TaskCoupling-v0"] = (
    "wbc_bench.envs.task_coupling:TaskCouplingEnv",
    "hands held forward: CoM step, hand step or unmodelled hand weights (thesis E11, E12: task coupling)")
ENVS["wbc_bench/Kneel-v0"] = (
    "wbc_bench.envs.kneel:KneelEnv",
    "balance solely on both knees (3 x 18 cm pads) on a bench, pushed on the back (thesis E15)")
ENVS["wbc_bench/KneeSupport-v0"] = (
    "wbc_bench.envs.knee_support:KneeSupportEnv",
    "knees (point contacts) against a support in front; CoM and hands shifted forwards (thesis E13)")
ENVS["wbc_bench/KneeRest-v0"] = (
    "wbc_bench.envs.knee_rest:KneeRestEnv",
    "contact sequence: right hand on a wall, lift the right foot, right knee on a rest, release the hand (thesis E14)")
ENVS["wbc_bench/TablePress-v0"] = (
    "wbc_bench.envs.table_press:TablePressEnv",
    "both hands pressed 9 cm into a fixed table, held 5 s, released (thesis E16: interaction-aware balancing)")
ENVS["wbc_bench/WallStep-v0"] = (
    "wbc_bench.envs.wall_step:WallStepEnv",
    "hands on a wall, previewed CoM and hip-pitch reference steps (thesis E17: anticipative balancing)")
ENVS["wbc_bench/Stairs-v0"] = (
    "wbc_bench.envs.stairs:StairsEnv",
    "quasi-static stair climbing with a hand rail: step-to contact sequence (thesis 9.1.2, E18)")

#: Residual-RL ids (issue [F]): id -> (base env id, one-line description). MCB runs at 1 kHz
#: in torque mode underneath; the agent adds torques bounded by 10 % of tau_max at 50 Hz
#: (``wbc_bench.baselines.residual``). Kept out of ``ENVS``: they are wrappers (torque mode
#: only), not category envs, so the sweep over ``ENVS`` does not cover them.
RESIDUAL_ENVS: dict[str, tuple[str, str]] = {
    "wbc_bench/ResidualStand-v0": ("wbc_bench/Stand-v0", "MCB + bounded residual torques of an agent (50 Hz) on Stand-v0"),
    "wbc_bench/ResidualPush-v0": ("wbc_bench/Push-v0", "MCB + bounded residual torques of an agent (50 Hz) on Push-v0"),
}


#: Training envs that are no category env (kept out of ``ENVS`` for the same reason): id ->
#: (entry point, one-line description).
TRAINING_ENVS: dict[str, tuple[str, str]] = {
    "wbc_bench/BalanceMixture-v0": ("wbc_bench.baselines.mixture:CategoryMixtureEnv",
                                    "one standing-balance category env per episode, drawn at reset (training)"),
}


def register_envs() -> None:
    for env_id, (entry, _) in {**ENVS, **TRAINING_ENVS}.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, disable_env_checker=False)
    for env_id, (base, _) in RESIDUAL_ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="wbc_bench.baselines.residual:make_residual_env",
                         kwargs={"env_id": base}, disable_env_checker=False)
