"""What a mission is: the arm, the mission file and its loading, detection methods, frames and stations."""
