namespace umbrella::simulate {}
