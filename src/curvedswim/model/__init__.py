"""The model layer: a layout read safely, its surfaces, its SymPy derivation, the SymPy to CasADi
translation and the numeric model."""
