"""The paper's reported numbers, transcribed once, for the "paper" columns beside ours.

These are the only hand-entered numbers in the kit, and they are the paper's, not ours:
every number in an "ours" column comes from a run of the kit. Source: Shafer & Gal,
"Towards End to End Motion Planning and Execution for Autonomous Underwater Vehicles
Using Reinforcement Learning" (tables named after their LaTeX labels).
"""

from __future__ import annotations

# Success counts (successes, episodes) per area: (seen or unseen, area label).
AREAS = ("Near Cube", "Behind Cone", "Near Cylinder")

# tab:tests: no noise, training fog (0.03).
TESTS = {
    "seen": {"Near Cube": (20, 20), "Behind Cone": (19, 20), "Near Cylinder": (20, 20)},
    "unseen": {"Near Cube": (12, 20), "Behind Cone": (20, 20), "Near Cylinder": (2, 20)},
}

# tab:tests_noise: the paper's sensor-noise preset.
TESTS_NOISE = {
    "seen": {"Near Cube": (20, 20), "Behind Cone": (18, 20), "Near Cylinder": (20, 20)},
    "unseen": {"Near Cube": (12, 20), "Behind Cone": (20, 20), "Near Cylinder": (5, 20)},
}

# tab:tests_fog: fog 0.1 and noise on every sensor but the sonar.
TESTS_FOG = {
    "seen": {"Near Cube": (22, 22), "Behind Cone": (22, 22), "Near Cylinder": (22, 22)},
    "unseen": {"Near Cube": (8, 20), "Behind Cone": (22, 22), "Near Cylinder": (8, 20)},
}

# Low-level policy: 20 random goals, within 20 cm and 11 degrees.
LOW_LEVEL = (20, 20)

# tab:trajectory_length: (avg, std, min, max) in metres.
TRAJECTORY_RRT_STAR = {
    "behind_cone": (16.68, 0.09, 16.56, 16.76),
    "cone_cylinder": (8.42, 0.03, 8.39, 8.46),
    "cube_cone": (10.16, 0.06, 10.07, 10.23),
    "far_behind_cone": (25.29, 0.17, 25.13, 25.53),
}
TRAJECTORY_LEARNED = {
    "behind_cone": (15.67, 0.00, 15.67, 15.67),
    "cone_cylinder": (8.51, 0.02, 8.49, 8.53),
    "cube_cone": (10.55, 0.20, 10.21, 10.88),
    "far_behind_cone": (26.67, 0.27, 26.13, 26.98),
}
TRAJECTORY_POTENTIAL_FIELD = {  # the paper marks two of these rows "placeholder"
    "behind_cone": (18.80, 0.03, 18.77, 18.87),
    "cone_cylinder": (8.32, 0.01, 8.29, 8.34),
    "cube_cone": (10.65, 0.01, 10.64, 10.67),
    "far_behind_cone": (26.67, 0.02, 25.61, 26.71),
}

# tab:sensor_noise: sensor, parameter, value with unit.
SENSOR_NOISE = (
    ("Pose", "Position noise (sigma_pos)", "0.1 m"),
    ("Pose", "Rotation noise (sigma_rot)", "0.0001 rad"),
    ("IMU", "Linear accel. (sigma_a)", "0.012 m/s^2"),
    ("IMU", "Angular vel. (sigma_omega)", "0.0001 rad/s"),
    ("DVL", "Velocity noise (sigma_v)", "0.05 m/s"),
    ("Sonar", "Additive sigma (sigma_add)", "0.05"),
    ("Sonar", "Multiplicative sigma (sigma_mult)", "0.1"),
    ("Sonar", "Range sigma (sigma_range)", "0.025 m"),
    ("Sonar", "Azimuth artifacts", "0"),
)

# The MDPs' sizes (paper, section "Markov Decision Process"): observation shapes.
OBSERVATIONS = {"camera": (84, 84, 3), "sonar": (100, 100, 3), "HL state": (21,), "LL state": (39,)}

# Demonstrations recorded before HL training ("we recorded 80 demonstrations").
DEMONSTRATIONS = 80
