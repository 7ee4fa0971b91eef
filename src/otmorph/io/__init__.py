"""File formats: scans, paint directories, images, artifacts."""
