"""napari glue: sample data now; widgets, reader and writer come with the plugin.

Nothing here holds an algorithm: functions convert between layers and the core's arrays.
"""
