name: peskin4
