# Filled in by the service work.
