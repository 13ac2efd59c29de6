"""`kiwi ui`: the live web page for the robot (drawing, run control, live view); docs/ui.md."""
