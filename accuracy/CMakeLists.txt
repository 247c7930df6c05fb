# Filled in by the accuracy work.
