// Placeholder so the render stage library has a source until its code lands.
