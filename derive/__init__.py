"""pneupass derivations: symbolic models (sympy), their CasADi translation and C emission.

Physics modules (`gas`, `valve`, `actuator`, `chamber`, ...) hold one law each and take their
parameters either as sympy symbols (for proofs) or as numbers from a model file (for emission).
"""
__version__ = "0.1.0"
