"""Ground control: alert intake, incidents, dispatch, the vehicle link and the operator CLI."""
