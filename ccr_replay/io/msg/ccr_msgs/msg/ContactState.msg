# Oracle state of one contact of the object (DESIGN §3.3). All vectors in the plane frame P.
# Which contact: "hand", "ground", "wall_left" or "wall_right".
string name
# Contact geometry: "none", "point" or "flush" (line contact).
string geometry
# Contact mode: "none", "stick", "slide_positive" or "slide_negative". The sign is that of the
# tangential sliding velocity: hand -> d s_h/dt (hand moving along +t_h relative to the object);
# ground -> d s_g/dt (object moving along +x); walls -> object moving along +y.
string mode
# Contact points in P [m]: one for a point contact, the two ends of the contact segment for flush.
float64[] points_x
float64[] points_y
# Indices of the object vertices (object frame order, CCW) that are in this contact.
int32[] object_vertices
# Unit contact normal in P, pointing into the object.
float64 normal_x
float64 normal_y
# Net contact force on the object [N]: normal component (>= 0) and tangential component along
# the tangent (normal rotated by -90 deg, i.e. (n_y, -n_x)).
float64 f_normal
float64 f_tangent
# Relative tangential sliding speed at the contact [m/s], signed as the mode.
float64 slip_velocity
