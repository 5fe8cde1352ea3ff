"""The exact nonlinear Whipple bicycle (knife-edge wheels rolling without slip)."""
