//! Link collision shapes (parry3d-f64), posed by forward kinematics.
