"""Pictures: segmentation figures (numpy rasteriser) and, later, pyrender previews."""
