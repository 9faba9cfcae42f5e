# placeholder: filled by the eval stage
