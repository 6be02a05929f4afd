"""Body kinds: what a body materialises (particles, links, anchors)."""
