"""The dynamics layer: schemes, the march, the body's right-hand side, the environment's laws,
stick-slip and SO(3)."""
