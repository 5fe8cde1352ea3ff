"""Linear theory of the Whipple-Carvallo bicycle (Meijaard et al. 2007; Papadopoulos 1987)."""
