# CQ-editor example: open this file in CQ-editor (with gearcad installed next to cadquery:
#   pip install "gearcad[cadquery]") and press Render. As a plain script it writes harmonic_drive.step.
import cadquery as cq  # noqa: F401  (CQ-editor expects it)

from gearcad.api import Drive
from gearcad.config import template_path

drive = Drive.from_config(template_path("fifty"))  # or a config of your own
assembly = drive.cadquery_assembly()  # cadquery.Assembly with named, coloured parts

if "show_object" in globals():
    show_object(assembly, name="harmonic drive")  # noqa: F821 - provided by CQ-editor
else:
    assembly.export("harmonic_drive.step")
    print("wrote harmonic_drive.step")
