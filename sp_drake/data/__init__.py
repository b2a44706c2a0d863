"""The SP dataset: generation, format, validation, loading, augmentation."""
