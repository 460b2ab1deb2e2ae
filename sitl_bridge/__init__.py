"""The simulated world: terrain and fire, the sensor network, simulated UGVs, the SITL bridge."""
