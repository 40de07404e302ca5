namespace umbrella::fab {}
