# One event of the contact configuration controller's primitive sequence (DESIGN §3.3, §4).
# Published on change: once when a primitive starts (event "start") and once when it ends
# (event "stop"). Increments are commanded relative to the state at the primitive's start.
std_msgs/Header header
# Position of this primitive in the scenario's sequence, from 0.
uint32 index
# Primitive name, one of: pivot, slide_object_left, slide_object_right, slide_hand_left,
# slide_hand_right, wall_pivot, slide_hand_wall_left, slide_hand_wall_right, corner_pivot,
# jog, hold.
string primitive
# "start" or "stop".
string event
# Commanded object rotation increment theta_o [rad], CCW positive.
float64 delta_theta_o
# Commanded ground-contact sliding increment s_g [m], along +x of the plane frame P.
float64 delta_s_ground
# Commanded hand sliding increment s_h [m], along the palm tangent t_h.
float64 delta_s_hand
# Planned duration of the primitive [s].
float64 duration
