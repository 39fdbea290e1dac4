"""napari glue: the widgets the manifest names (`_widgets`: one factory for the stage widgets,
the mesh widget, the properties widget), the stage chain (`_chain`), the conversion between
layers and the core's arrays (`_convert`), the reader and writer (`_io`) and sample data.

Nothing here holds an algorithm: functions convert between layers and the core's arrays.
"""
