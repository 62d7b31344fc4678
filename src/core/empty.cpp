// Keeps libraries whose area has no sources yet linkable.
