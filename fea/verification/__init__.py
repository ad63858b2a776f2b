"""The verification problems with closed-form answers (``swg verify``) and the small gmsh
models they are solved on.
"""
