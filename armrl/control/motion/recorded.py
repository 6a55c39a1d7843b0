"""A recorded joint motion read from a CSV or NPZ file and interpolated smoothly."""
