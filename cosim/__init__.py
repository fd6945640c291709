"""Co-simulation of uams-cosim FMUs: runners, results and the command line."""
