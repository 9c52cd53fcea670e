// Placeholder so the io stage library has a source until its code lands.
