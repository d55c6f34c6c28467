"""The compiled kinematics every check shares: the DH chain's frames for a batch of poses (:mod:`.chain`)."""
