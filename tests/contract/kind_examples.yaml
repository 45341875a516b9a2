# One non-degenerate config entry per registered variation kind, used by the contract tests.
# A new kind must add an entry here (test_every_kind_has_an_example fails otherwise).
grasp_pose: {type: grasp_pose, x_m: [-0.017, 0.017], z_m: [0.0, 0.014], y_rot_deg: [-10.0, 10.0], z_rot_deg: [0, 90, 180, 270], thin_peg_x_scale: 0.6}
peg_hole_shape: {type: peg_hole_shape, choices: [arrow, circle, cross, diamond, hexagon, key, line, pentagon, u]}
body_shape: {type: body_shape, peg: [cube, cylinder, octagonal, cube-thin], hole: [cube, cylinder, octagonal]}
floor_texture: {type: floor_texture, choices: [blue-wood, clay, metal, red-wood]}
object_colour: {type: object_colour, rgb: [0.0, 1.0]}
lighting: {type: lighting, direction_deg: [0.0, 28.6], ambient: [-0.1, 0.1], diffuse: [-0.1, 0.1], specular: [-0.1, 0.1], off_probability: 0.5, off_ambient: 0.1, off_diffuse: 0.4}
camera_pose: {type: camera_pose, translation_m: [-0.04, 0.04], rotation_deg: [0.0, 5.0]}
sensor_noise: {type: sensor_noise, force_std_n: 5.0, torque_std_nm: 0.15, position_std_m: 0.001, rotation_std_rad: 0.01}
model_attribute: {type: model_attribute, element: geom, names: ["peg_col*", "hole_col*"], attribute: friction, component: 0, range: [0.005, 0.5]}
observation_noise: {type: observation_noise, key: proprio, std: 0.002}
