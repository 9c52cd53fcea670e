// Placeholder so the preprocess stage library has a source until its code lands.
