"""kinematics.io: robot descriptions read and written: URDF (:mod:`kinematics.io.urdf`) and DH
tables (:mod:`kinematics.io.dh`)."""
