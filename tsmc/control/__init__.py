"""The controller and one control step as data: laws, their pieces, actuation."""
