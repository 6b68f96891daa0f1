// Implementation pending; see the header for the contract.
