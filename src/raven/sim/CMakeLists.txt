# placeholder: filled by the sim stage
