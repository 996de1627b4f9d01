"""Appel workbench: shaded engineering line art after Appel (1968), for FreeCAD and pen plotters.

Layers (imports one way only): cpp core (_appel) <- engine (numpy) <- output <- app / gui (FreeCAD).
"""

__version__ = "0.1.0"
