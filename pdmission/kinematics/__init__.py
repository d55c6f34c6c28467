"""The compiled kinematics every check shares: the DH chain (:mod:`.chain`), the signed distances of capsules and
boxes (:mod:`.distances`) and the clearance checks' pass from joint vectors to distances (:mod:`.bodies`)."""
