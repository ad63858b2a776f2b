"""Code every stage uses: the input error, atomic files and staging folders, plane rotations,
the plot style.

It sits below every stage package (synthesis, meshing, fea, postprocess, cases): any of them may
import it, and it imports nothing of swg.
"""
