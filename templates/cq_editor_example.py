# CQ-editor example: open this file in CQ-editor (with gearcad installed next to cadquery:
#   pip install "gearcad[cadquery]") and press Render.
import cadquery as cq  # noqa: F401  (CQ-editor expects it)

from gearcad.api import Drive

drive = Drive.from_config(__file__.replace("cq_editor_example.py", "fifty.toml"))
assembly = drive.cadquery_assembly()  # cadquery.Assembly with named, coloured parts

try:
    show_object(assembly, name="harmonic drive")  # noqa: F821 - provided by CQ-editor
except NameError:  # plain python: export instead
    assembly.export("harmonic_drive.step")
