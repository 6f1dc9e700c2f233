"""Platform dynamics as pure functions plus parameter records (arm, vessel, unicycle)."""
