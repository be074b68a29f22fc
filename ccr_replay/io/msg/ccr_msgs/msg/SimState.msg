# Simulator oracle (DESIGN §3.3): the true state, for validation only. Nothing but tests,
# metrics and the simulator's own checks may read it. All poses and vectors in the plane frame P
# (x right, y up, gravity -y); angles CCW, wrapped to (-pi, pi].
std_msgs/Header header
# True hand (palm contact-face centre, TCP) pose in P [m, m, rad].
float64 x_h
float64 y_h
float64 theta_h
# True object pose in P (object frame at the polygon's area centroid) [m, m, rad].
float64 x_o
float64 y_o
float64 theta_o
# Hand sliding s_h = t_h . (r_h - r_o) [m] (eq. 2.2) and ground sliding s_g [m] (x of the ground
# contact point relative to its value at trial start).
float64 s_hand
float64 s_ground
# Ground height in P [m].
float64 h_ground
# True friction coefficients: palm-object, object-ground, object-wall.
float64 mu_hand
float64 mu_ground
float64 mu_wall
# Object mass including added mass [kg] and its centre of mass in the object frame [m].
float64 mass
float64 com_x
float64 com_y
# Object vertices in P [m], CCW, same order as the shape library.
float64[] vertices_x
float64[] vertices_y
# True (noise-free) wrench exerted by the hand on the object, in P, torque about the TCP
# [N, N, N m].
float64 f_x
float64 f_y
float64 tau
# Name of the primitive being executed ("" when idle).
string primitive
# Every contact of the object.
ccr_msgs/ContactState[] contacts
# True pose of the camera optical frame in `base` (the /tf_static one is "as calibrated", i.e.
# perturbed). Identity quaternion with zero position when the scene has no camera.
geometry_msgs/Pose camera_in_base
