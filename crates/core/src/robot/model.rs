//! G1 model description (kinematic tree); filled in next.
