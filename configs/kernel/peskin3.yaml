name: peskin3
