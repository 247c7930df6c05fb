# Filled in by the server work.
