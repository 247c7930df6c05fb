# Filled in by the sim work.
