"""Names, nominal poses and numbers of the insertion scene shared by the env and its tests.

World frame (the authors' code): z up, **y is the insertion axis** (peg arm at -y pushes toward
+y), x points toward the front camera. Lengths in metres, angles in radians unless named ``_deg``.
"""

import numpy as np

CONTROL_HZ = 20
PHYSICS_DT_S = 0.002
SUBSTEPS = round(1.0 / CONTROL_HZ / PHYSICS_DT_S)  # 25 physics steps per action
HORIZON = 200
ACTION_SCALE_M = 0.003  # +-1 action = +-3 mm of peg-target motion per control step
# the peg target stays within +-10 cm of its nominal centre per axis: a whole episode of one-sided
# actions (200 x 3 mm) would otherwise carry it 0.6 m away, past the arm's reach
WORKSPACE_HALF_M = 0.1

INSERTION_POINT = np.array([0.0, 0.0, 0.625])
NOMINAL_HALF_GAP_M = 0.0465  # object centres at y = -+0.0465 (targets overlap the contact by 5.8 mm)
PEG_CENTRE = INSERTION_POINT + [0.0, -NOMINAL_HALF_GAP_M, 0.0]
HOLE_CENTRE = INSERTION_POINT + [0.0, NOMINAL_HALF_GAP_M, 0.0]

# Object frames in the world, columns = object x, y, z axes (object local +y points out of the
# working face). They follow from the authors' eef targets (Euler (-+90 deg, 0, 0))
# and the mount below: the peg looks along world +y, the hole object's opening along world -y, and
# both have local z = world x. Peg local (x, z) maps to world (-z, x), hole local (x, z) to (z, x):
# the hole's outline is the peg's mirrored in local x (see ``HOLE_OUTLINE_MIRROR_X``).
PEG_FRAME = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
HOLE_FRAME = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
HOLE_OUTLINE_MIRROR_X = True

# Object mount in the gripper's eef frame (the authors' code): object x -> eef y, object y (insertion)
# -> eef z (approach), object z -> eef x; centre 15 mm out along the approach axis.
MOUNT_POS_EEF = np.array([0.0, 0.0, 0.015])
MOUNT_ROT_EEF = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

ROBOT_BASES = (np.array([-0.6, -0.5, 0.5]), np.array([-0.6, 0.5, 0.5]))  # wall-mounted, facing +x
ROBOT_BASE_EULER = (0.0, np.pi / 2, np.pi / 2)
# Joint configurations near the canonical grasp (the authors' code); only a warm start for the IK.
NOMINAL_QPOS = (
    np.array([-1.932, 3.206, 2.166, -2.230, 0.3631, 0.00086]),
    np.array([1.934, -0.06427, -2.166, -0.9114, -0.3631, -0.00086]),
)

# Success (the authors' evaluation, measured in the hole's frame): lateral within the 4.75 mm clearance and
# centre distance < 77.5 mm along insertion, i.e. >= 21.3 mm of the 22.8 mm peg inserted.
SUCCESS_TOL_M = np.array([0.00475, 0.0775, 0.00475])
MAX_FORCE_N = 100.0
MAX_TORQUE_NM = 6.0
FT_CHECK_FROM_STEP = 10  # the authors' evaluation checks the F/T limits from step 10 on
FT_HISTORY = 32

ARMS = ("left", "right")  # left = robot0 holds the peg, right = robot1 holds the hole object
OBJECTS = ("peg", "hole")
WRIST_CAMERAS = ("left_wrist", "right_wrist")
# Facts §1.10: 10 cm below the left wrist (above the right one), ~15 cm behind the eef, pitched
# 15 deg toward the approach axis, fovy 75 deg; given in the gripper's eef frame (z = approach).
WRIST_CAMERA_POS_EEF = np.array([0.0, 0.101, -0.145])
WRIST_CAMERA_PITCH_DEG = 15.0
WRIST_CAMERA_FOVY_DEG = 75.0

# Floor textures shipped with robosuite (the authors' 6 training + 14 evaluation floors,
# plus green-wood, which they ship without an arena). All are loaded into every model so a floor
# change is a runtime material switch, not a rebuild. Floors with one repeat (the authors' code).
FLOOR_TEXTURES = (
    "blue-wood", "brass-ambra", "ceramic", "clay", "dark-wood", "light-wood",
    "cream-plaster", "gray-felt", "gray-plaster", "gray-woodgrain", "light-gray-floor-tile",
    "light-gray-plaster", "metal", "pink-plaster", "red-wood", "steel-brushed", "steel-scratched",
    "wood-tiles", "wood-varnished-panels", "yellow-plaster", "green-wood",
)  # fmt: skip
FLOOR_SINGLE_REPEAT = ("dark-wood", "metal")
CANONICAL_FLOOR = "light-wood"
FLOOR_TEXTURE_PX = 256  # enough for 84 px views; keeps compile time and GL memory small

# The two views the authors' keyboard operator watched (the authors' code): world-fixed cameras,
# fovy 45 deg, shown at 640 x 640. The overhead view shows world x and y (the insertion axis), the
# front view world z and y. ``view_pixel_m`` is what one of their pixels spans at the insertion point.
TELEOP_VIEWS = {"overhead": np.array([0.0, 0.0, 1.325]), "frontview": np.array([1.0, 0.0, 0.7])}
TELEOP_VIEW_FOVY_DEG = 45.0
TELEOP_VIEW_PX = 640


def view_pixel_m(view: str) -> float:
    """Metres one pixel of the authors' 640 px ``view`` spans at the insertion point."""
    distance = float(np.linalg.norm(TELEOP_VIEWS[view] - INSERTION_POINT))
    return 2.0 * distance * np.tan(np.radians(TELEOP_VIEW_FOVY_DEG / 2)) / TELEOP_VIEW_PX
