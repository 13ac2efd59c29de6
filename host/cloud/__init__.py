"""The robot/cloud split (docs/cloud.md): robot/ and service/, shared/ the contract they both import, study/."""
