# placeholder: filled by the source stage
