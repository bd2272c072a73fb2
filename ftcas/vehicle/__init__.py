"""Vehicle components (quarter car, half car) and their set-ups with ftcas or point-contact tires."""
