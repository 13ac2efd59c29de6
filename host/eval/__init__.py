"""The controller evaluation: controllers x scenarios x disturbances on the lockstep emulator."""
