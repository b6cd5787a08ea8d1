"""The command line's commands, one module per layer (frames, kinematics, drivers) and the demo;
``framekin.cli`` parses the arguments and calls them."""
