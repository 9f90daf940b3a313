"""Printed prototypes: printer checks, clearance coupons, the bill of materials, print advice, the slicer.

Pure numpy/shapely/manifold3d (no CAD kernel): the coupons are extruded
polygons, the checks read the profiles and the resolved dimensions.
"""
