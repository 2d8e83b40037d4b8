"""Pictures of a swimmer: the animation's scene, its tracks and words, and the animation itself."""
