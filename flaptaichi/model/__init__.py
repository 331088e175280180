"""The model's definition: configuration schema, column layouts, input distributions and limit states."""
