# Filled in by the sensor-sim work.
