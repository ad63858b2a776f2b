"""The 360 deg gear model: flexspline and circular spline rings on the rigid wave generator,
the kinematic mounting guess, the load path (mounting, closure, torque levels), the band
submodels and the nodal stresses of its solution.
"""
