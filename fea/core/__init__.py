"""The FE solver core, free of the gear: materials, elasticity forms and their vectorised
assembly, P2 boundary facets and penalty contact, the driven-rotation constraint, Newton's
method and the Newton system with its sparse direct and Krylov solves.
"""
