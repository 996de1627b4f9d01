"""The FreeCAD GUI layer: commands, task panel, preferences, view providers (the only Qt/FreeCADGui importers)."""
