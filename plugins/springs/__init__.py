"""Spring laws."""
