# dem: particles, contacts, walls, integrator, measurements. Knows the geometry layer's wall query only.
