"""The opt-in cross-check against CalculiX: Abaqus/CalculiX input decks from swg's arrays, the
readers of what ccx writes, and the reduced sector model that swg and ccx both solve.
"""
