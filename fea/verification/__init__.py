"""The verification problems with closed-form answers (``swg verify``) and the small gmsh
models they are solved on.

- ``verify``: the registry of ``swg verify`` (``PROBLEMS``, by name, in the order of ``all``).
- ``checks``: the ``Check`` every problem returns; the assembly of its bodies.
- ``elastic``: Lame's thick ring, the annulus in torsion (no contact).
- ``block_contact``: the contact patch test and Coulomb sliding between two blocks.
- ``hertz``: a cylinder on a block, against Hertz and the NAFEMS-style roller.
- ``ring_mounting``: a plain ring on the rigid wave generator.
- ``hertz_submodel``: the Hertz problem resolved by driven patches (the band submodels' check).
- ``shapes``: the gmsh models.
"""
